#include "model/checkpoint_file.h"

#include <algorithm>

#include "core/error.h"

namespace occloop::model {
namespace {

/// One "key: <int>" line of the embedded config YAML.
int EmbeddedConfigInt(const std::string& bytes, const std::string& key, const std::string& path) {
  const std::string needle = "\n" + key + ": ";
  const size_t at = bytes.find(needle);
  size_t end = at == std::string::npos ? at : at + needle.size();
  int value = 0;
  bool digits = false;
  while (end != std::string::npos && end < bytes.size() && bytes[end] >= '0' && bytes[end] <= '9' && value < 100000) {
    value = value * 10 + (bytes[end] - '0');
    digits = true;
    ++end;
  }
  if (!digits || value <= 0) {
    throw InputError(path, key, "no embedded PreWorld config with " + key + " found in the checkpoint (give --render-size WxH)");
  }
  return value;
}

}  // namespace

CheckpointImageSize ReadCheckpointImageSize(const std::string& bytes, const std::string& path) {
  // A zip: local file header first, end-of-central-directory record (22 bytes
  // plus a comment of at most 64 KiB) last.
  const bool zip = bytes.rfind("PK\x03\x04", 0) == 0;
  const size_t tail = std::min<size_t>(bytes.size(), 22 + 65535);
  const bool complete = bytes.size() >= 22 && bytes.find("PK\x05\x06", bytes.size() - tail) != std::string::npos;
  if (!zip || !complete) {
    throw InputError(path, "", std::string("not a PreWorld checkpoint: expected a torch archive (zip), got ") +
                                   (zip ? "a truncated one (no end-of-archive record)" : "another file type"));
  }
  return {EmbeddedConfigInt(bytes, "image_width", path), EmbeddedConfigInt(bytes, "image_height", path)};
}

}  // namespace occloop::model
