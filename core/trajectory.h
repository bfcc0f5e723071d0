// A planned trajectory: 6 waypoints at 0.5 s (3 s horizon) in the ego frame
// at decision time, as the paper and nuScenes planning benchmarks use.
#pragma once

#include <array>
#include <string>

#include "core/geometry.h"
#include "core/time_base.h"

namespace occloop {

struct Trajectory {
  /// p_E[k] is the rear-axle position at t + 0.5 (k + 1) s in the ego frame at t.
  std::array<Vec2, kHorizonWaypoints> p_E{};

  bool AllFinite() const;
  /// Poses in world given the decision-time ego pose, headings from the
  /// direction of travel (the current heading when the step is ~0).
  std::array<Pose2, kHorizonWaypoints> ToWorld(const Pose2& X_WE) const;
  /// Position at time tau in [0, 3] s after the decision, starting from the
  /// origin at tau = 0, piecewise linear between waypoints.
  Vec2 PositionAt(double tau_s) const;
  std::string DebugString() const;
};

/// A trajectory holding the current velocity for 3 s (ego frame: along +x).
Trajectory ConstantVelocityTrajectory(double speed_mps, double yaw_rate_rps = 0.0);

}  // namespace occloop
