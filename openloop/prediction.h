// A sample's prediction, and the prediction folder that stores one per
// sample (torch-free: `occloop score` and the fuzz targets read it without a
// model).
//
// Prediction folder (written by `occloop openloop --dump DIR`, read by
// `occloop score DIR`): per sample token
//   DIR/<token>/occ.npz    key `semantics` uint8 (200, 200, 16) at t; optional
//                          `semantics_1s`, `semantics_2s`, `semantics_3s`
//   DIR/<token>/traj.json  {"trajectory": [[x, y], ... 6 waypoints]} (metres,
//                          ego frame at t, 0.5 s apart); a bare list of six
//                          [x, y] pairs is accepted too
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/trajectory.h"
#include "openloop/dataset.h"

namespace occloop::openloop {

struct SamplePrediction {
  /// t, t+1 s, t+2 s, t+3 s; each 640 000 labels when present.
  std::array<std::optional<std::vector<uint8_t>>, 4> occupancy;
  std::optional<Trajectory> trajectory;
  /// Why a part is absent (category empty when it is present or simply not predicted).
  std::array<SkipReason, 4> occupancy_missing;
  SkipReason trajectory_missing;
  double latency_ms = 0.0;
};

/// Writes `pred` for `token` into the prediction folder format (atomic writes).
/// @throws std::runtime_error on an IO failure.
void WriteDumpedPrediction(const std::string& dir, const std::string& token, const SamplePrediction& pred);

/// Reads one sample's prediction from the folder format (see
/// MakeDumpPredictorFactory).
SamplePrediction ReadDumpedPrediction(const std::string& dir, const std::string& token);

}  // namespace occloop::openloop
