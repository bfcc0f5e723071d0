// What can be read from a PreWorld checkpoint file without torch: whether it
// is a whole torch archive, and the camera image size of the config it embeds.
// A torch archive is an uncompressed zip whose pickled strings appear
// verbatim, so the embedded config's "image_width: <int>" lines can be found
// in its bytes. The loader (model::LoadPreWorldModel) reads the rest.
#pragma once

#include <string>

namespace occloop::model {

struct CheckpointImageSize {
  int width = 0, height = 0;
};

/// `bytes` are the contents of the checkpoint file `path` (named in errors).
/// @throws InputError when the bytes are not a whole zip archive (no local
///   header first, or no end-of-central-directory record in the last 64 KiB)
///   or embed no positive image_width / image_height.
CheckpointImageSize ReadCheckpointImageSize(const std::string& bytes, const std::string& path);

}  // namespace occloop::model
