// Occ3D labels.npz (and any .npy member) through ReadOcc3dLabels and
// DecodeNpy: the arrays or an InputError.
#include "core/error.h"
#include "core/npz.h"
#include "datasets/nuscenes.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = occloop::fuzz::Scratch() + "/labels.npz";
  occloop::fuzz::WriteBytes(path, data, size);
  try {
    occloop::ReadOcc3dLabels(path);
  } catch (const occloop::InputError&) {
  }
  try {
    occloop::DecodeNpy(std::string(reinterpret_cast<const char*>(data), size), path, "x");
  } catch (const occloop::InputError&) {
  }
  return 0;
}
