// Re-timing a candidate onto the safety gate's longitudinal limits (check 4
// of planner/safety_gate.h) before the gate sees it: the model's trajectory
// head predicts waypoints that ask for more acceleration than the gate allows
// (the first segment most often: a planned speed above the current one), and
// the gate would refuse them whole. A trajectory smoother of this kind stands
// between a learned planner and the controls in most stacks; here it is an
// opt-in step of GatedPlanner (GateConfig::project_candidate), and the gate
// still checks everything, curvature included.
//
// The path is the candidate's: each segment keeps its direction, and only
// the segment speeds v_k = |p_k - p_(k-1)| / 0.5 s change, clamped in time
// order to what the gate's finite differences accept from the previous one
// (acceleration within [-max_decel, max_accel], the first against the
// current speed over 0.25 s; jerk within +-max_jerk; 0 <= v <= max_speed),
// each limit shrunk by kProjectionMargin; the waypoints are re-integrated from
// them. The curvature is left alone: bending the path to the curvature limit
// was tried and opens turns off the lane (MODEL_CARD.md, "Kinematic
// projection"). A candidate that already passes, has a non-finite waypoint,
// or still fails the kinematic check after re-timing (a path too curved, or a
// stop from full braking, which asks for more jerk than the limit to stay
// stopped) is returned unchanged, and the gate rejects it as before.
#pragma once

#include "core/trajectory.h"
#include "planner/safety_gate.h"

namespace occloop {

/// Each kinematic limit is used at this fraction, so that rounding never
/// makes a projected trajectory fail the gate's own check.
inline constexpr double kProjectionMargin = 0.98;

struct ProjectionResult {
  Trajectory trajectory;  ///< the projected candidate, or the candidate itself
  bool changed = false;   ///< true when trajectory differs from the candidate
};

/// @throws std::invalid_argument when limits does not validate.
ProjectionResult ProjectToKinematicLimits(const Trajectory& candidate, double current_speed_mps, const GateConfig& limits);

}  // namespace occloop
