// Analytically rendered training samples for model tests and benchmarks: a
// solid ground (top at ground_top_m) and axis-aligned boxes in world, seen by
// a camera rig on an ego driving along world +x at constant speed. Every
// pixel's depth, semantics and colour come from exact ray casts; the Occ3D
// labels mark voxels whose centre lies in the ground or a box; the camera
// mask marks voxels the pixels' rays pass through up to their hit.
#pragma once

#include <string>
#include <vector>

#include "model/trainer.h"

namespace occloop::testing {

struct SyntheticBox {
  double x0, x1, y0, y1, z0, z1;  ///< world metres
  uint8_t cls;                    ///< Occ3D class
};

struct SyntheticScene {
  std::vector<SyntheticBox> boxes;
  double ground_top_m = 0.6;
  uint8_t ground_class = 11;  ///< driveable surface
  double speed_mps = 3.2;     ///< 1.6 m per keyframe
};

/// The sample at keyframe `current` (ego at x = speed * 0.5 s * current),
/// with `history` previous and `future` next keyframes.
model::TrainingSample MakeSyntheticSample(const SyntheticScene& scene, const CameraRig& rig, int current, int history,
                                          int future, const std::string& token, bool with_masks = true);

/// Two different block-aligned scenes (1.6 m blocks) for the overfit tests.
std::vector<SyntheticScene> TwoTestScenes();

}  // namespace occloop::testing
