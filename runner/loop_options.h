// What drives a closed-loop run besides the scenario: the planner, what the
// planner is told (perception), the world model, rendering and outputs.
//
// Planners (--planner): "expert" (SUMO drives), every MakePlanner name
// (planner/planner.h), and two that need --model:
//   "model"       the model's 6 waypoints, driven raw (a non-finite
//                 trajectory or a model error: emergency stop);
//   "model+gate"  the model's waypoints as the candidate of a GatedPlanner
//                 (safety gate, OMPL fallback, emergency stop). The default
//                 whenever --model is given without --planner.
// Perceptions (--perception):
//   "oracle"            every agent of the WorldState, exact boxes; no occupancy.
//   "oracle-occupancy"  ground-truth occupancy from the voxeliser for the gate
//                       (no agent list): grid t is the voxelised scene at the
//                       decision; grids t+1/2/3 s are the same scene with every
//                       agent moved at constant velocity (box centre + v*h,
//                       yaw kept), re-voxelised, centred on the current ego
//                       pose. (The true future is not known in closed loop.)
//   "model"             the model's predicted occupancy (t, +1, +2, +3 s), no
//                       agent list. After a model error the previous decision's
//                       prediction is used (stale by 0.5 s), none before the first.
//   Default: "model" when --model is given, else "oracle".
#pragma once

#include <string>
#include <vector>

#include "planner/planner_config.h"

namespace occloop {

inline constexpr const char* kModelPlanner = "model";
inline constexpr const char* kModelGatedPlanner = "model+gate";
inline constexpr const char* kOraclePerception = "oracle";
inline constexpr const char* kOracleOccupancyPerception = "oracle-occupancy";
inline constexpr const char* kModelPerception = "model";

struct LoopOptions {
  std::string planner = "expert";
  std::string perception;        ///< "" = the default (see above); Resolve() fills it
  std::string model_spec;        ///< model/registry.h spec; "" = no model
  int render_width = 0;          ///< camera images per view; 0 = the model's input size
  int render_height = 0;
  int model_threads = 1;         ///< torch intra-op threads (fixed: results must not depend on -j)
  bool video = false;            ///< write video.mp4 per run
  /// The gate, fallback and tracker settings (--planner-config,
  /// docs/planner-config.md); the defaults without a file.
  PlannerConfig planner_config;
  /// The file planner_config was read from ("" = none): what an exec'd
  /// worker is handed (`occloop worker --planner-config FILE`).
  std::string planner_config_file;

  bool uses_model() const { return !model_spec.empty(); }
  bool model_planner() const { return planner == kModelPlanner || planner == kModelGatedPlanner; }
  /// Rendering and voxelisation are needed (model input, GT occupancy, video).
  bool needs_sensors() const { return uses_model() || perception == kOracleOccupancyPerception || video; }

  /// Fills the default perception and checks the combination.
  /// @throws std::invalid_argument naming the option: unknown planner or
  ///   perception, a model planner or perception without --model, the expert
  ///   with --model or a non-oracle perception, model_threads < 1, a
  ///   negative or half-given render size.
  void Resolve();
  /// Fills a render size of 0 when sensors are needed: the model's input size
  /// (model/registry.h ModelInputSize), else kDefaultRenderWidth x Height.
  /// @throws InputError for a model whose input size cannot be read, or a
  ///   TorchScript module (any size: --render-size must be given).
  void ResolveRenderSize();
};

/// "oracle", "oracle-occupancy", "model".
std::vector<std::string> PerceptionNames();

}  // namespace occloop
