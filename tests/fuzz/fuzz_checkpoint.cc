// A checkpoint file's bytes through ReadCheckpointImageSize, the torch-free
// check that runs before torch reads a checkpoint: the size or an InputError.
#include "core/error.h"
#include "model/checkpoint_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    occloop::model::ReadCheckpointImageSize(std::string(reinterpret_cast<const char*>(data), size), "fuzz.ckpt");
  } catch (const occloop::InputError&) {
  }
  return 0;
}
