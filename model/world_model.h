// The world-model interface the closed loop calls (docs/architecture.md, "The loop").
// Plain C++: no torch types here, so any folder may include it.
//
// A WorldModel turns one Observation (six camera images for the current
// keyframe and k history keyframes, calibration, ego poses, ego state, route
// command) into a Prediction (Occ3D occupancy now and 1, 2, 3 s ahead and six
// 0.5 s trajectory waypoints). Bad observations (wrong shapes, NaN poses) and
// numerical failures (NaN outputs) come back as a Status, never as a crash.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_rig.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/occupancy.h"
#include "core/trajectory.h"

namespace occloop::model {

/// An 8-bit RGB image, row-major HxWx3 (R, G, B per pixel).
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> data;  ///< width * height * 3 bytes
  bool ShapeOk() const { return width > 0 && height > 0 && data.size() == static_cast<size_t>(width) * height * 3; }
};

/// The six images of one keyframe and where the ego was.
struct ObservationFrame {
  std::vector<RgbImage> images;       ///< one per rig camera, in rig order
  Isometry3 X_WE = Isometry3::Identity();  ///< ego pose in world at this keyframe
  double t_s = 0.0;
};

/// Route command (AD-MLP / nuScenes planning convention).
enum class RouteCommand { kLeft = 0, kStraight = 1, kRight = 2 };

/// ST-P3's rule: the command of a point `left_m` to the left of the ego (ego
/// frame y): left at 2 m or more, right at -2 m or less, else straight. The
/// open-loop samples apply it to the ego's position 3 s ahead, the closed loop
/// to the route point its lookahead reaches.
RouteCommand CommandFromLateralOffset(double left_m);

/// Number of entries of the ego-state vector: 7 rows of 3 (PreWorld's
/// plan_head input, velocity_dim 3 x (past_frame 5 + 2)).
constexpr int kEgoStateDim = 21;
using EgoStateVector = std::array<float, kEgoStateDim>;

/// One keyframe of ego motion, in the ego frame of that keyframe.
struct EgoMotionSample {
  double vx_mps = 0.0, vy_mps = 0.0, yaw_rate_rps = 0.0;
};

/// The 21-number ego state, rows of 3:
///   rows 0..4: (vx m/s, vy m/s, yaw rate rad/s) at keyframes t-2 s .. t
///              (0.5 s apart, oldest first; missing history repeats the oldest
///              sample given),
///   row 5:     (ax m/s^2, ay m/s^2, yaw acceleration rad/s^2) at t, from the
///              last two samples over kKeyframeDt_s,
///   row 6:     the route command one-hot (left, straight, right).
/// @param history oldest first, the last entry is the current keyframe.
/// @throws std::invalid_argument when history is empty or not finite.
EgoStateVector MakeEgoState(const std::vector<EgoMotionSample>& history, RouteCommand command);

struct Observation {
  CameraRig rig;  ///< intrinsics at the images' resolution; X_EC camera-to-ego
  /// frames[0] is the current keyframe, frames[1..k] history, newest first.
  std::vector<ObservationFrame> frames;
  EgoStateVector ego_state{};
  RouteCommand command = RouteCommand::kStraight;
  bool want_probabilities = false;  ///< fill Prediction::probabilities
};

struct Prediction {
  /// Occupancy on the Occ3D grid at t, t+1 s, t+2 s, t+3 s. grids[0] is
  /// centred on the current ego pose; grid h > 0 on the pose the predicted
  /// trajectory reaches at t + h s (what PreWorld forecasts: each future
  /// frame in its own ego frame, as Occ3D labels future keyframes).
  OccupancyForecast occupancy;
  /// Per horizon, kNumOcc3dClasses x num_voxels probabilities, class-major
  /// ([c][x][y][z]); empty unless Observation::want_probabilities.
  std::vector<std::vector<float>> probabilities;
  Trajectory trajectory;  ///< 6 waypoints, ego frame at t
  double latency_ms = 0.0;   ///< wall time of Predict
};

class WorldModel {
 public:
  virtual ~WorldModel() = default;
  /// Ok, or kInvalidInput (shapes, camera count, non-finite poses/state,
  /// fewer history frames than the model needs) or kNumericalError (NaN in
  /// the outputs). On error *out is unspecified.
  virtual Status Predict(const Observation& obs, Prediction* out) = 0;
  /// "preworld:<ckpt>", "copy-paste:<inner>", ...
  virtual std::string Name() const = 0;
  /// History keyframes the model uses (Observation::frames.size() - 1 needed).
  virtual int HistoryFrames() const = 0;
};

/// Checks the parts of an Observation every model relies on: at least one
/// frame, each with rig.cameras.size() images of the rig's resolution, finite
/// poses and ego state, `min_history` history frames.
Status ValidateObservation(const Observation& obs, int min_history);

/// Wraps any model: its current occupancy copied to t+1, t+2, t+3 s (the
/// static-world baseline: every copy keeps the current grid's labels and
/// X_WE, only t_s changes); the trajectory is the inner model's.
std::unique_ptr<WorldModel> MakeCopyPasteModel(std::unique_ptr<WorldModel> inner);

}  // namespace occloop::model
