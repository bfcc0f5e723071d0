// The `idm` baseline planner (a classical reference like nuPlan's IDM
// planner): drive along the route centreline at the Intelligent Driver Model
// speed for the lead obstacle in the ego's path corridor.
//
// Lead obstacle = the nearest of
//   - a perceived agent whose box overlaps the corridor ahead,
//   - a static prop (StaticMap::props()) whose box overlaps the corridor,
//   - a red light ahead (PlannerInput.signals: 'r'/'R'/'u', or yellow 'y'/'Y'
//     when the ego can still stop at the comfortable deceleration), treated as
//     a stopped obstacle at the stop line;
// where the corridor is the route polyline +- (ego half-width + corridor_margin_m),
// from the ego's route progress to lookahead_m ahead. Gaps are measured along
// the route from the ego's front bumper (rear axle + 2.542 m) to the
// obstacle's nearest corner; SignalState::distance_m is taken as measured from
// the front bumper (SUMO's getNextTLS convention).
//
// IDM:  a = a_max [1 - (v / v0)^delta - (s* / s)^2],
//       s* = s_min + v T + v (v - v_lead) / (2 sqrt(a_max b)),
// integrated at 0.1 s for 3 s (lead at constant speed), acceleration clipped
// to [-max_decel_mps2, a_max], speed >= 0, never past the lead's rear.
// Output: 6 waypoints on the route at the integrated arc lengths, in the ego
// frame at decision time; the ego's current lateral offset from the centreline
// fades out linearly over offset_fade_m.
#pragma once

#include <string>

#include "planner/planner.h"

namespace occloop {

struct IdmParams {
  double target_speed_mps = 13.9;   ///< v0 (no lane speed reaches the planner; 50 km/h)
  double headway_s = 1.5;           ///< T
  double min_gap_m = 2.0;           ///< s_min
  double max_accel_mps2 = 1.0;      ///< a_max
  double comfortable_decel_mps2 = 2.0;  ///< b
  double delta = 4.0;               ///< acceleration exponent
  double max_decel_mps2 = 8.0;      ///< clip on IDM braking (emergency)
  double corridor_margin_m = 0.5;   ///< corridor half-width = ego half-width + this
  double lookahead_m = 80.0;        ///< how far ahead obstacles are considered
  double offset_fade_m = 15.0;      ///< lateral offset fades to 0 over this arc length

  /// @throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

/// The lead the IDM reacts to (for tests and logs).
struct IdmLead {
  bool present = false;
  std::string what;         ///< "agent <id>", "prop <id>", "red light <tls_id>"
  double gap_m = 0.0;       ///< bumper-to-obstacle along the route, >= 0
  double speed_mps = 0.0;   ///< along the route
};

/// Copyable; no state between decisions.
class IdmPlanner final : public Planner {
 public:
  /// @throws std::invalid_argument when params do not validate.
  explicit IdmPlanner(IdmParams params = {});
  std::string name() const override { return "idm"; }
  /// @throws std::invalid_argument for a null map or a map without a route.
  PlanResult Plan(const PlannerInput& input) override;
  /// The lead obstacle for this input (what Plan reacts to).
  IdmLead FindLead(const PlannerInput& input) const;
  /// IDM acceleration for speed v, gap s and lead speed v_lead (no lead: gap = inf).
  double Acceleration(double v_mps, double gap_m, double v_lead_mps) const;
  const IdmParams& params() const { return params_; }

 private:
  IdmParams params_;
};

}  // namespace occloop
