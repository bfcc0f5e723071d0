// The OMPL fallback: when the safety gate rejects the candidate, search a
// car-like path (OMPL 1.5 DubinsStateSpace, forward only) from the ego pose
// to a goal region ahead on the route, valid under the same checks as the
// gate, within a deterministic iteration budget; then time-parameterise it
// into 6 waypoints.
//
// Problem (ego frame at the decision):
//   state      SE(2) Dubins, turning radius max(1 / max_curvature_per_m,
//              v_plan^2 / max_lateral_accel_mps2); v_plan = ego speed clamped
//              to [min_speed_mps, max_speed_mps].
//   validity   SafetyGate::CheckPose (occupancy, agents + props, drivable)
//              with the ego box grown by clearance_m on every side,
//              at time tau = (Dubins distance from the start) / v_plan: a
//              state at arc length s is taken to be reached at s / v_plan.
//   sampling   route-aligned: arc length in [s_ego - behind_m, s_goal + ahead_m],
//              lateral offset within +-sample_lateral_m, heading = route
//              heading +- sample_heading_rad (own RNG, seeded per call).
//   goal       route progress >= s_ego + max(goal_min_progress_m, v_plan * 3 s),
//              |lateral| <= goal_lateral_m (the lane or an adjacent one),
//              heading within goal_heading_rad of the route's.
//   planner    geometric RRT (range range_m; exact nearest neighbour under the
//              Dubins distance, a linear scan pruned by the Euclidean lower
//              bound; motions checked along one Dubins path each,
//              by TimedDubinsMotionValidator), then a deterministic greedy
//              shortcut (furthest valid Dubins connection).
//   budget     max_iterations RRT iterations (default 500) end a search that
//              finds no goal, so the result never depends on machine speed or
//              load. budget_ms (default 0: off) adds an opt-in wall-clock
//              limit, counted from the start of Plan, for users who need a
//              latency bound more than reproducibility: when it fires before
//              the cap, the search stops there, the result says
//              budget_exceeded (FallbackResult, GateDecision, and
//              "budget_exceeded" in the detail) and is no longer
//              reproducible. The cap is checked first, so a search that
//              reaches the cap is never affected by the clock.
//              max_iterations = 0 with budget_ms > 0 is a clock-only search
//              (not reproducible); one of the two must be set. How the cap
//              was chosen: planner/README.md, "Benchmark notes".
// Time parameterisation: speed from the current speed towards v_plan at
// accel_mps2 / decel_mps2; on an approximate path, also slowing to stop at the
// path's end (v <= sqrt(2 decel (L - s))); past an exact path's end the
// trajectory continues straight. The result must pass SafetyGate::Check, else
// no trajectory is returned (status kInfeasible, detail says why).
//
// Statuses (values, never exceptions; OMPL's style):
//   kExactSolution  a path reaching the goal region, trajectory accepted by the gate
//   kApproximate    only with use_approximate: no goal reached; the closest
//                   path (>= min_approx_progress_m of progress) stops at its
//                   end and passes the gate (a controlled stop short of the
//                   blockage instead of an emergency stop)
//   kTimeout        the iteration cap (or, with budget_exceeded, the clock's
//                   safety net) ran out before the goal was reached (and no
//                   approximate path was used)
//   kInfeasible     the start pose is invalid, or the path's trajectory fails the gate
//
// Determinism: OMPL 1.5 seeds every default-constructed ompl::RNG from one
// process-wide generator (ompl::RNG::setSeed may only be called before the
// first RNG exists); the planner therefore calls setSeed(kOmplProcessSeed)
// once per process, and draws all samples from its own sampler whose RNG is
// constructed with the per-call seed (FallbackConfig.seed). RRT's own RNG is
// only used for goal biasing, which needs a sampleable goal; this goal region
// is not sampleable, so it is never used. Hence the same inputs and seed give
// the same path whenever the search ends by finding a solution or by the
// iteration cap (the default); only a search cut off by the clock
// (budget_exceeded) depends on machine speed.
// OMPL's console messages go to occloop::Log() at debug level.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/name_value.h"
#include "core/trajectory.h"
#include "planner/planner.h"
#include "planner/safety_gate.h"

namespace occloop {

enum class FallbackStatus { kExactSolution, kApproximate, kTimeout, kInfeasible };
/// The one fallback-status vocabulary of the project: GateDecision's
/// fallback_status_name, the runner's steps.jsonl and metrics' DecisionRecord
/// .fallback_status all use these strings ("" when the fallback did not run):
///   kExactSolution "exact", kApproximate "approximate", kTimeout "timeout",
///   kInfeasible "infeasible".
/// A fallback *success* (metrics' fallback_successes) is a status that yields a
/// trajectory: "exact" or "approximate" (FallbackResult.has_trajectory).
const char* FallbackStatusName(FallbackStatus status);
/// True for "exact" and "approximate" (the statuses with a trajectory); false
/// for every other string, "" included.
bool IsFallbackSuccessName(std::string_view name);

/// The seed passed to ompl::RNG::setSeed once per process.
constexpr uint32_t kOmplProcessSeed = 20240601;

struct FallbackConfig {
  double budget_ms = 0.0;              ///< opt-in wall-clock limit, 0 = none (see "budget" above)
  long max_iterations = 500;           ///< RRT iterations: the deterministic budget; 0 = only the clock
  uint32_t seed = 1;                   ///< per-call sampler seed
  double min_speed_mps = 2.0;
  double max_speed_mps = 8.0;
  double max_curvature_per_m = 0.2;    ///< keep <= GateConfig.max_curvature_per_m
  double max_lateral_accel_mps2 = 3.0;
  double accel_mps2 = 1.5;
  double decel_mps2 = 3.0;
  double goal_min_progress_m = 12.0;
  double goal_lateral_m = 4.0;
  double goal_heading_rad = 0.5;
  bool use_approximate = false;        ///< accept OMPL's approximate path (kApproximate)
  double min_approx_progress_m = 2.0;
  double behind_m = 2.0;
  double ahead_m = 10.0;
  double sample_lateral_m = 6.0;
  double sample_heading_rad = 0.6;
  double range_m = 8.0;
  double validity_resolution_m = 0.25; ///< spacing of validity checks along motions
  double clearance_m = 0.2;            ///< ego box inflation during the search

  /// Every field, once (core/name_value.h): the `fallback:` section of a
  /// --planner-config file and of run.yaml (docs/planner-config.md).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OCCLOOP_NVP(budget_ms));
    a->Visit(OCCLOOP_NVP(max_iterations));
    a->Visit(OCCLOOP_NVP(seed));
    a->Visit(OCCLOOP_NVP(min_speed_mps));
    a->Visit(OCCLOOP_NVP(max_speed_mps));
    a->Visit(OCCLOOP_NVP(max_curvature_per_m));
    a->Visit(OCCLOOP_NVP(max_lateral_accel_mps2));
    a->Visit(OCCLOOP_NVP(accel_mps2));
    a->Visit(OCCLOOP_NVP(decel_mps2));
    a->Visit(OCCLOOP_NVP(goal_min_progress_m));
    a->Visit(OCCLOOP_NVP(goal_lateral_m));
    a->Visit(OCCLOOP_NVP(goal_heading_rad));
    a->Visit(OCCLOOP_NVP(use_approximate));
    a->Visit(OCCLOOP_NVP(min_approx_progress_m));
    a->Visit(OCCLOOP_NVP(behind_m));
    a->Visit(OCCLOOP_NVP(ahead_m));
    a->Visit(OCCLOOP_NVP(sample_lateral_m));
    a->Visit(OCCLOOP_NVP(sample_heading_rad));
    a->Visit(OCCLOOP_NVP(range_m));
    a->Visit(OCCLOOP_NVP(validity_resolution_m));
    a->Visit(OCCLOOP_NVP(clearance_m));
  }

  /// @throws std::invalid_argument naming the first bad field and its value
  ///   ("FallbackConfig.range_m must be > 0, got 0").
  void Validate() const;
};

struct FallbackResult {
  FallbackStatus status = FallbackStatus::kInfeasible;
  bool has_trajectory = false;   ///< true for kExactSolution and kApproximate
  Trajectory trajectory;         ///< ego frame; meaningful when has_trajectory
  double planning_time_ms = 0.0; ///< wall time including setup (not deterministic)
  long iterations = 0;           ///< RRT iterations run (<= FallbackConfig.max_iterations)
  /// The wall-clock limit (budget_ms) ended the search before the
  /// iteration cap: this result depends on machine speed and load.
  bool budget_exceeded = false;
  double path_length_m = 0.0;
  std::string detail;
  GateResult gate;               ///< the gate's verdict on the trajectory, when one was made
};

/// Stateless apart from its config; copyable. Plan() is const and re-entrant.
class FallbackPlanner {
 public:
  /// @throws std::invalid_argument when config does not validate.
  explicit FallbackPlanner(FallbackConfig config = {});

  /// `gate` must have been prepared with this decision's input (same ego
  /// pose, map); `input.map` must have a route.
  /// @throws std::invalid_argument for a null map or an empty route.
  FallbackResult Plan(const SafetyGate& gate, const PlannerInput& input) const;

  const FallbackConfig& config() const { return config_; }

 private:
  FallbackConfig config_;
};

/// Braking at decel_mps2 along the current heading until at rest (ego frame).
/// @throws std::invalid_argument when decel_mps2 <= 0.
Trajectory EmergencyStopTrajectory(double speed_mps, double decel_mps2);

}  // namespace occloop
