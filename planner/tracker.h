// Turns a chosen trajectory (6 waypoints, ego frame at decision time) into an
// ego pose every 0.1 s within kinematic limits (kinematic bicycle: bounded
// acceleration, deceleration, steering curvature and yaw rate).
#pragma once

#include "core/name_value.h"
#include "core/trajectory.h"
#include "core/world_state.h"

namespace occloop {

struct TrackerLimits {
  double max_accel_mps2 = 3.0;
  double max_decel_mps2 = 8.0;          ///< emergency braking
  double max_curvature_per_m = 0.2;     ///< 1 / minimum turning radius (5 m)
  double max_yaw_rate_rps = 1.0;
  double max_speed_mps = 35.0;
  double lookahead_min_m = 3.0;         ///< pure-pursuit look-ahead floor
  double lookahead_time_s = 0.8;        ///< look-ahead = max(min, speed * time)

  /// Every field, once (core/name_value.h): the `tracker:` section of a
  /// --planner-config file and of run.yaml (docs/planner-config.md).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OCCLOOP_NVP(max_accel_mps2));
    a->Visit(OCCLOOP_NVP(max_decel_mps2));
    a->Visit(OCCLOOP_NVP(max_curvature_per_m));
    a->Visit(OCCLOOP_NVP(max_yaw_rate_rps));
    a->Visit(OCCLOOP_NVP(max_speed_mps));
    a->Visit(OCCLOOP_NVP(lookahead_min_m));
    a->Visit(OCCLOOP_NVP(lookahead_time_s));
  }

  /// Every limit finite and > 0, lookahead_time_s finite and >= 0.
  /// @throws std::invalid_argument naming the first bad field and its value
  ///   ("TrackerLimits.max_accel_mps2 must be > 0, got 0").
  void Validate() const;
};

struct TrackerOutput {
  Pose2 X_WE;                 ///< pose after the step
  double speed_mps = 0.0;     ///< speed after the step
  double accel_mps2 = 0.0;    ///< applied acceleration
  double yaw_rate_rps = 0.0;  ///< applied yaw rate
};

/// Longitudinal: the target speed for a step is the speed implied by the
/// waypoint spacing of the 0.5 s segment holding the step's mid time, plus
/// 1/s x the along-path position error (clipped to +-2 m/s; not applied when
/// the segment speed is ~0, so a stop trajectory stops); acceleration clipped
/// to [-max_decel, max_accel]; the ego never reverses.
/// Lateral: pure pursuit on the waypoint polyline (starting at the decision
/// pose, extended past the last waypoint along its heading), curvature
/// clipped to max_curvature_per_m and to max_yaw_rate_rps / speed.
/// After the 3 s horizon it keeps the last segment's speed and heading.
/// Value type (copyable); Step is const, so one tracker serves one ego.
class Tracker {
 public:
  /// @throws std::invalid_argument when limits do not validate (TrackerLimits::Validate).
  explicit Tracker(TrackerLimits limits = {});

  /// Sets the trajectory to follow from now on; X_WE_decision is the ego
  /// pose the trajectory's frame refers to, t_decision_s the decision time.
  /// @throws std::invalid_argument for a non-finite waypoint.
  void SetTrajectory(const Trajectory& trajectory, const Pose2& X_WE_decision, double t_decision_s);
  /// One 0.1 s step from the current ego state (X_WE, speed_mps) at time t_s;
  /// returns the state at t_s + 0.1 s. @throws std::logic_error before SetTrajectory.
  TrackerOutput Step(const EgoState& ego, double t_s) const;

  const TrackerLimits& limits() const { return limits_; }

 private:
  TrackerLimits limits_;
  Trajectory trajectory_;
  Pose2 X_WE_decision_;
  double t_decision_s_ = 0.0;
  bool has_trajectory_ = false;
};

}  // namespace occloop
