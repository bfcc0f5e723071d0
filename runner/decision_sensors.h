// What the loop computes from the simulator at each decision when a world
// model, ground-truth occupancy or a video is involved (docs/architecture.md "The loop"):
//   DecisionSensors     render scene (render/scene.h) kept in step with the
//                       WorldState, the six views (render/rasteriser.h), the
//                       voxelised ground truth with mask_camera
//                       (render/voxeliser.h), and the oracle-occupancy forecast.
//   ObservationHistory  the model's Observation: current + k history keyframes
//                       of images and ego poses, ego-motion history, route command.
//   OccupancyScorer     online scoring of the model's occupancy: current
//                       prediction vs GT (mask_camera), and forecasts at 1/2/3 s
//                       against the GT voxelised when that future keyframe arrives.
//   MakeLoopPerception  the Perception of each --perception name: "oracle"
//                       (planner/planner.h OraclePerception), "oracle-occupancy"
//                       (the sensors' ground-truth forecast), "model" (the world
//                       model's latest occupancy).
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_rig.h"
#include "core/occupancy.h"
#include "core/static_map.h"
#include "core/world_state.h"
#include "metrics/occupancy.h"
#include "model/world_model.h"
#include "planner/planner.h"
#include "render/rasteriser.h"
#include "render/scene.h"
#include "render/voxeliser.h"

namespace occloop {

/// The grid `src` (centred on src.X_WE) seen from the ego pose X_WE_target:
/// for every target column the source column containing its centre (nearest
/// voxel, z kept: both grids share the ground plane); free where the centre
/// falls outside the source grid. Identity pose gives the same labels.
OccupancyGrid ResampleGridToPose(const OccupancyGrid& src, const Pose2& X_WE_target);

/// The world state `h_s` seconds ahead under constant velocity: every agent's
/// box centre moved by v_W * h (yaw, size and class kept); the ego, signals
/// and everything else unchanged except t_s += h.
WorldState ExtrapolateAgents(const WorldState& state, double h_s);

/// Route command from the route centreline: model::CommandFromLateralOffset of
/// the point `lookahead` ahead of the ego's arc length (max(10 m, 3 s at the
/// current speed)) in the ego frame (the rule the open-loop samples apply to
/// the 3 s endpoint). Straight when there is no route.
model::RouteCommand RouteCommandAt(const StaticMap& map, const EgoState& ego, double route_s_m);

class DecisionSensors {
 public:
  /// @param rig the cameras at the render resolution.
  /// @throws std::runtime_error when OSMesa cannot start; std::invalid_argument for an empty map.
  DecisionSensors(const StaticMap& map, const CameraRig& rig, int voxeliser_threads);

  /// Brings the scene to `state` (agents, lights, ego pose).
  void Update(const WorldState& state);
  /// Renders the rig at the last Update into views().
  void Render();
  /// Voxelises the scene at the last Update, with mask_camera, into labels();
  /// semantics.t_s and X_WE are those of the state.
  void ComputeGroundTruth();
  /// The oracle-occupancy forecast of loop_options.h: labels().semantics (call
  /// ComputeGroundTruth first) and the scene with agents moved at constant
  /// velocity to +1, +2, +3 s, re-voxelised, all centred on the current ego pose.
  /// Leaves the scene at the +3 s state (the next Update resets it).
  OccupancyForecast OracleForecast();

  const std::vector<CameraImages>& views() const { return views_; }
  const Occ3dLabels& labels() const { return labels_; }
  const CameraRig& rig() const { return rig_; }
  double last_render_ms() const { return render_ms_; }
  double last_voxelise_ms() const { return voxelise_ms_; }

 private:
  CameraRig rig_;
  RenderScene scene_;
  std::unique_ptr<Rasteriser> rasteriser_;
  Voxeliser voxeliser_;
  WorldState state_;
  std::vector<CameraImages> views_;
  Occ3dLabels labels_;
  double render_ms_ = 0.0, voxelise_ms_ = 0.0;
};

/// "oracle-occupancy": the voxelised ground truth at t and its constant-velocity
/// forecast to +1, +2, +3 s (DecisionSensors::OracleForecast; call
/// ComputeGroundTruth first), no agent list.
class OracleOccupancyPerception final : public Perception {
 public:
  /// `sensors` is borrowed and must outlive the perception.
  explicit OracleOccupancyPerception(DecisionSensors* sensors) : sensors_(sensors) {}
  std::string name() const override { return "oracle-occupancy"; }
  Perceived Perceive(const WorldState& world, const StaticMap& map) override;

 private:
  DecisionSensors* sensors_;
};

/// "model": the world model's occupancy forecast of its latest successful
/// prediction (none before the first), no agent list.
class ModelOccupancyPerception final : public Perception {
 public:
  /// `latest` is borrowed and must outlive the perception.
  explicit ModelOccupancyPerception(const std::optional<OccupancyForecast>* latest) : latest_(latest) {}
  std::string name() const override { return "model"; }
  Perceived Perceive(const WorldState& world, const StaticMap& map) override;

 private:
  const std::optional<OccupancyForecast>* latest_;
};

/// The Perception of a --perception name (runner/loop_options.h), built once
/// per episode; `sensors` and `model_occupancy` are borrowed (null when the
/// name does not need them). @throws std::invalid_argument for an unknown
/// name or a missing source.
std::unique_ptr<Perception> MakeLoopPerception(const std::string& name, DecisionSensors* sensors,
                                               const std::optional<OccupancyForecast>* model_occupancy);

/// Keeps the keyframes the model sees and builds its Observation.
class ObservationHistory {
 public:
  /// @param history_frames k (the model's HistoryFrames()).
  ObservationHistory(CameraRig rig, int history_frames);
  /// Adds the keyframe of `state` with the images just rendered.
  void Push(const WorldState& state, const std::vector<CameraImages>& views);
  /// The Observation at the last Push: frames newest first (fewer history
  /// frames than k at the start of an episode: the model repeats the oldest),
  /// ego state from up to 5 keyframes of motion, `command`.
  model::Observation Build(model::RouteCommand command) const;

 private:
  CameraRig rig_;
  int history_frames_;
  std::deque<model::ObservationFrame> frames_;       ///< newest first, at most k + 1
  std::deque<model::EgoMotionSample> motion_;        ///< oldest first, at most 5
};

/// Online occupancy scoring of one episode (metrics/occupancy.h).
///   current:  prediction grid t vs GT at t over mask_camera (docs/metrics.md 3D).
///   forecast: the prediction made at keyframe n, grid +h s resampled into the
///             ego frame of keyframe n + 2h (ResampleGridToPose), vs the GT
///             voxelised there, full grid; a sample counts once all three
///             horizons have arrived (keyframe n + 6). A keyframe without a
///             prediction (model error) leaves a gap: its forecasts are not scored.
/// Keeps the last 6 keyframes' forecast grids and the GT of the last 4.
class OccupancyScorer {
 public:
  /// One keyframe: its GT labels and the model's prediction (null after a model error).
  void Add(const Occ3dLabels& gt, const model::Prediction* prediction);
  const OccupancyConfusion& current() const { return current_; }
  const ForecastAccumulator& forecast() const { return forecast_; }
  /// Flat keys for result.json metrics (null when nothing was scored):
  /// occupancy_miou, occupancy_iou, occupancy_samples, forecast_miou_1s/2s/3s,
  /// forecast_miou_avg, forecast_iou_avg, forecast_samples; and the detail
  /// objects "occupancy" (per-class IoU) and "forecast".
  void AddToMetrics(nlohmann::json* metrics) const;

 private:
  struct Keyframe {
    bool has_prediction = false;
    std::array<OccupancyGrid, 3> forecast;  ///< +1, +2, +3 s
    OccupancyGrid gt;
  };
  std::deque<Keyframe> ring_;  ///< oldest first, at most 7 (n-6 .. n)
  OccupancyConfusion current_;
  ForecastAccumulator forecast_;
};

}  // namespace occloop
