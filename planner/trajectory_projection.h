// Projecting a candidate onto the safety gate's kinematic limits (check 4 of
// planner/safety_gate.h) before the gate sees it: the model's trajectory head
// predicts waypoints that ask for more acceleration or curvature than the
// gate allows (its first segment most often: a planned speed above the
// current one), and the gate would refuse them whole. A trajectory smoother
// of this kind stands between a learned planner and the controls in most
// stacks; here it is an opt-in step of GatedPlanner (GateConfig::
// project_candidate), and the gate still checks everything else.
//
// The projection keeps the candidate's path shape and timing where it can:
//   1. speeds: segment speeds v_k = |p_k - p_(k-1)| / 0.5 s, clamped in time
//      order to what the gate's finite differences accept from the previous
//      one (acceleration within [-max_decel, max_accel], the first against
//      the current speed over 0.25 s; jerk within +-max_jerk; 0 <= v <=
//      max_speed), each limit shrunk by kProjectionMargin;
//   2. headings: segment directions, each turn from the previous segment (the
//      first from the current heading, +x) clamped to the largest the gate's
//      curvature check accepts for the new segment lengths (where both are at
//      least min_segment_for_curvature_m; shorter segments are not checked);
//   3. waypoints re-integrated from the new speeds and headings.
// A candidate that already passes, or has a non-finite waypoint, is returned
// unchanged; so is one whose projection still fails the check (it can: a
// stop from full braking asks for more jerk than the limit to stay stopped),
// and the gate rejects it as before.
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
