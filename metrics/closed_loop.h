// Closed-loop driving metrics of one scenario run (docs/metrics.md, "Closed loop").
// Pure: fed core types (world states, the static map, decisions), it never
// touches the simulator. Collisions are exact FCL OBB tests every 0.1 s.
//
// Definitions (docs/metrics.md describes them for users; this header fixes
// every choice and is the authority where the two differ):
// - collision: the ego box (EgoBox) overlapping or touching an agent's box or
//   a StaticMap prop, tested with FCL at every recorded step. A contact episode
//   with one party (consecutive steps in contact) counts once, at its first step.
//   Each collision is classified as nuPlan's no_ego_at_fault_collisions does
//   (CollisionEvent::kind), in this order: "stopped_ego" (|ego speed| <
//   kStoppedSpeed_mps), "stopped_other" (a prop, or an agent slower than
//   kStoppedSpeed_mps), "rear" (the other's box centre lies behind the ego's
//   rear-axle line), "front" (the ego's front edge touches the other's box),
//   else "lateral". At fault: "stopped_other" and "front" always; "lateral" when
//   the ego was not within its own lane at first contact (EgoWithinItsLane:
//   straddling a lane boundary, on the opposite carriageway or off the
//   drivable area); never "stopped_ego" or "rear". So a vehicle that runs a red
//   light into the side of an ego driving in its lane is not the ego's fault.
// - off-road: a step is off-road when any ego box corner is outside
//   StaticMap::IsDrivable. An off-road episode is a run of consecutive off-road
//   steps lasting more than 0.5 s (more than 5 steps, each step stands for 0.1 s).
//   When the map has no lane or junction polygon the check is not applied.
// - progress: the rear axle projected on StaticMap::route_W() with a monotone
//   hint (search window +-10 m around the previous arc length, so a route that
//   passes near itself cannot make it jump); progress_m = s(last step) - s(first
//   step). route_completion = progress_m / (route length - s(first step)),
//   clamped to [0, 1], and 1 when the ego arrived (WorldState.ego_arrived). A run
//   that ends early (timeout, stop) keeps what was driven.
// - progress_ratio = progress_m / expert progress (NaN, written null, without an
//   expert or when the expert made no progress).
// - red-light violation: a rising edge of WorldState.ego_in_junction where the
//   most recent step before it (looking back at most 1 s) that lists a signal
//   within kRedLightDistance_m had its nearest such signal red.
// - min TTC: every step, the ego (box, current velocity) and every agent and
//   prop (box, velocity) are extrapolated at constant velocity (yaw held); the
//   first time within 10 s their boxes collide (FCL, sampled every 0.05 s inside
//   the window where the bounding circles overlap, refined by bisection to
//   1 ms). Only parties ahead of the ego's rear axle, not already in contact,
//   and only while the ego moves (|speed| >= kStoppedSpeed_mps). +inf (null)
//   when never on a collision course.
// - comfort, on nuPlan's smoothed signals: longitudinal acceleration
//   (EgoState.accel_mps2) smoothed with a Savitzky-Golay filter (order 2,
//   window 7 — nuPlan uses 8; an odd window keeps the fit centred); jerk = the
//   Savitzky-Golay derivative (order 2, window 15) of the smoothed acceleration;
//   yaw rate = the Savitzky-Golay derivative (order 2, window 15) of the
//   unwrapped heading. Windows shrink to the series length (odd, >= 3); edges
//   use the polynomial fitted to the first/last window (scipy's "interp" mode).
//   Comfortable when every |a| <= 4 m/s^2, |jerk| <= 4 m/s^3, |yaw rate| <=
//   0.95 rad/s.
// - log divergence: ego rear-axle position at step time t against the expert
//   log at index round(t / 0.1), over the times both exist; ADE mean, FDE at the
//   last matched time. nullopt (null) without an expert.
// - safety gate: from DecisionRecords. A rejection is gate_accepted == false; a
//   fallback success is a rejection whose fallback_status is a success name
//   (IsFallbackSuccessName: "exact" or "approximate"; the vocabulary is
//   documented once, in planner/fallback_planner.h); emergency stops are
//   counted from emergency_stop.
// - driving score = route_completion x 0.5^(at-fault pedestrian collisions) x
//   0.6^(at-fault vehicle/two-wheeler collisions) x 0.65^(at-fault static
//   collisions) x 0.7^(red-light violations) x 0.7^(off-road episodes).
// - at_fault_collisions_per_100km = at_fault_collisions / (distance_driven_m /
//   1e5); 0 when nothing was driven and nothing hit, NaN (null) when an at-fault
//   collision happened without driving.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/static_map.h"
#include "core/trajectory.h"
#include "core/world_state.h"

namespace occloop {

constexpr double kStoppedSpeed_mps = 0.1;
constexpr double kRedLightDistance_m = 5.0;
constexpr double kOffroadMinDuration_s = 0.5;
constexpr double kTtcHorizon_s = 10.0;
/// nuPlan's comfort bounds (an episode is comfortable within all three).
struct ComfortBounds {
  double max_abs_accel_mps2, max_abs_jerk_mps3, max_abs_yaw_rate_rps;
};
inline constexpr ComfortBounds kComfort{4.0, 4.0, 0.95};
/// Bench2Drive's driving-score multipliers, one per infraction.
struct InfractionPenalties {
  double pedestrian, vehicle, static_prop, red_light, offroad;
};
inline constexpr InfractionPenalties kPenalty{0.5, 0.6, 0.65, 0.7, 0.7};

/// The expert's log: ego pose every 0.1 s (episode time t = 0.1 * index).
struct ExpertLog {
  std::vector<Pose2> X_WE;
  double route_progress_m = 0.0;  ///< how far along the route the expert got
  nlohmann::json ToJson() const;
  /// @throws InputError naming `file` on a malformed log.
  static ExpertLog FromJson(const nlohmann::json& j, const std::string& file);
};

/// One planner decision (2 Hz), as the safety gate saw it.
struct DecisionRecord {
  double t_s = 0.0;
  Trajectory candidate;          ///< what the planner/model proposed
  Trajectory chosen;             ///< what was driven
  bool gate_accepted = true;
  std::string reject_reason;     ///< "", "collision", "offroad", "infeasible", "nan"
  std::string fallback_status;   ///< FallbackStatusName (planner/fallback_planner.h), "" when no fallback ran
  bool emergency_stop = false;
  double planning_time_ms = 0.0;
  nlohmann::json ToJson() const;
};

/// True when every corner of the ego box lies on the drivable area and, while
/// the ego is on a normal (not internal, not ':'-prefixed) lane, each corner
/// lies in that lane's polygon, a junction polygon or an internal lane's
/// polygon: not straddling into a neighbouring or opposing lane. Inside a
/// junction (internal lane; SUMO's internal lanes overlap by design) only the
/// drivable-area test applies. Maps without lane polygons: always true.
bool EgoWithinItsLane(const std::array<Vec2, 4>& corners_W, const std::string& ego_lane_id, const StaticMap& map);

struct CollisionEvent {
  double t_s = 0.0;              ///< first contact
  std::string other_id;
  std::string other_class;       ///< Occ3D class name of the agent or prop
  bool is_static = false;        ///< a StaticMap prop
  /// "stopped_ego" | "stopped_other" | "rear" | "front" | "lateral" (see the top of this file)
  std::string kind;
  bool ego_within_lane = true;   ///< EgoWithinItsLane at first contact
  bool at_fault = true;
  double ego_speed_mps = 0.0;
  nlohmann::json ToJson() const;
};

struct ClosedLoopMetrics {
  std::vector<CollisionEvent> collisions;   ///< each contact episode once
  int at_fault_collisions = 0;
  int at_fault_pedestrian_collisions = 0;
  int at_fault_vehicle_collisions = 0;      ///< vehicles and two-wheelers
  int at_fault_static_collisions = 0;
  double distance_driven_m = 0.0;
  double at_fault_collisions_per_100km = 0.0;
  bool offroad = false;                     ///< any corner off the drivable area > 0.5 s
  int offroad_events = 0;                   ///< off-road episodes longer than 0.5 s
  double offroad_time_s = 0.0;              ///< total time with a corner off the drivable area
  double route_length_m = 0.0;
  double progress_m = 0.0;                  ///< along the route
  double progress_ratio = 0.0;              ///< progress over the expert's (1 for the expert); NaN without one
  double route_completion = 0.0;            ///< share of the route driven
  int red_light_violations = 0;
  double min_ttc_s = 0.0;                   ///< +inf (written as null) when never on a collision course
  // Comfort (nuPlan bounds).
  bool comfortable = true;
  double max_abs_accel_mps2 = 0.0, max_abs_jerk_mps3 = 0.0, max_abs_yaw_rate_rps = 0.0;
  // Log divergence against the expert.
  std::optional<double> ade_m, fde_m;
  // Safety gate.
  int decisions = 0, gate_rejections = 0, fallback_successes = 0, emergency_stops = 0;
  std::map<std::string, int> gate_rejection_reasons;  ///< reason -> count ("" is written "unspecified")
  double driving_score = 0.0;
  double duration_s = 0.0;

  /// Deterministic: keys sorted, numbers rounded to 1e-6, non-finite as null.
  nlohmann::json ToJson() const;
};

/// Arc length of `p_W` on `route` near `hint_s_m` (monotone tracking); a
/// negative hint searches the whole route.
double RouteArcLength(const Polyline2& route, const Vec2& p_W, double hint_s_m);
/// How far a pose sequence progressed along `route` (last minus first arc length).
double RouteProgress(const Polyline2& route, const std::vector<Pose2>& X_WE);

/// nuPlan-style Savitzky-Golay smoothing / differentiation of a uniformly
/// sampled series: least-squares polynomial of `poly_order` over `window`
/// samples (odd; shrunk to the series length), centred inside, the first/last
/// window at the edges. deriv 0 smooths, 1 differentiates (per second, `dt_s`).
/// @throws std::invalid_argument if window is even or poly_order >= window.
std::vector<double> SavitzkyGolay(const std::vector<double>& y, int window, int poly_order, int deriv, double dt_s);

/// The series the metrics above are computed from, one entry per recorded
/// step (0.1 s), for plots (report/ draws them; timeline.json keeps them).
/// ttc_s: the smallest time to collision at that step over the parties the
/// min-TTC metric considers (+inf when none is on a collision course or the
/// ego stands). nearest_agent_m: the gap between the ego's footprint and the
/// nearest agent's (0 in contact; +inf with no agent). accel_mps2: the
/// smoothed longitudinal acceleration the comfort metric bounds.
struct EpisodeTimeline {
  std::vector<double> t_s, x_m, y_m, yaw_rad, speed_mps, accel_mps2, ttc_s, nearest_agent_m;
  std::vector<bool> offroad;           ///< a corner off the drivable area (false on maps without one)
  std::vector<double> red_light_t_s;   ///< red-light violations
  std::vector<Vec2> route_W;           ///< the route's polyline points
  std::vector<Vec2> expert_W;          ///< the expert's path (every step), empty without one
  /// Columnar ("t_s": [...], ...), numbers rounded to 1e-3, non-finite as null.
  nlohmann::json ToJson() const;
};

/// Accumulates an episode step by step, then computes the metrics.
/// Copyable (it holds a borrowed map and value data).
class ClosedLoopRecorder {
 public:
  /// `map` is borrowed and must outlive the recorder.
  explicit ClosedLoopRecorder(const StaticMap& map);

  /// Every 0.1 s step, including t = 0.
  /// @throws std::invalid_argument if t_s does not increase.
  void AddStep(const WorldState& world);
  void AddDecision(const DecisionRecord& decision);

  /// The ego's path so far, one pose per step (the expert log in expert runs),
  /// with route_progress_m = RouteProgress of that path.
  ExpertLog EgoLog() const;
  const std::vector<DecisionRecord>& decisions() const { return decisions_; }

  /// @param expert the expert's log for this scenario and seed, when known.
  ClosedLoopMetrics Finish(const ExpertLog* expert) const;
  /// The per-step series of the recorded steps.
  EpisodeTimeline Timeline(const ExpertLog* expert) const;

 private:
  const StaticMap& map_;
  std::vector<WorldState> steps_;
  std::vector<DecisionRecord> decisions_;
};

}  // namespace occloop
