#include "planner/trajectory_projection.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace occloop {

ProjectionResult ProjectToKinematicLimits(const Trajectory& candidate, double current_speed_mps, const GateConfig& limits) {
  const SafetyGate gate(limits);  // validates limits
  ProjectionResult out{candidate, false};
  if (!candidate.AllFinite() || gate.CheckKinematics(candidate, current_speed_mps).passed) return out;

  const double dt = kKeyframeDt_s, m = kProjectionMargin;
  const double accel = m * limits.max_accel_mps2, decel = m * limits.max_decel_mps2, jerk = m * limits.max_jerk_mps3;
  const double vmax = m * limits.max_speed_mps;
  constexpr int n = kHorizonWaypoints;

  // The candidate's segments: speeds and directions (a segment shorter than
  // 1 mm keeps the previous direction).
  std::array<double, n> v{}, heading{};
  Vec2 prev = Vec2::Zero();
  double h = 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec2 d = candidate.p_E[k] - prev;
    v[k] = d.norm() / dt;
    if (d.norm() >= 1e-3) h = std::atan2(d.y(), d.x());
    heading[k] = h;
    prev = candidate.p_E[k];
  }

  // 1. Speeds, in time order, within what the gate's differences accept.
  double v_prev = std::max(0.0, current_speed_mps), a_prev = 0.0;
  for (int k = 0; k < n; ++k) {
    const double span = k == 0 ? 0.5 * dt : dt;  // the gate's acceleration interval
    double a_lo = -decel, a_hi = accel;
    if (k >= 1) {
      const double jerk_span = k == 1 ? 0.75 * dt : dt;
      a_lo = std::max(a_lo, a_prev - jerk * jerk_span);
      a_hi = std::min(a_hi, a_prev + jerk * jerk_span);
    }
    const double lo = std::max(0.0, v_prev + a_lo * span), hi = std::min(vmax, v_prev + a_hi * span);
    const double vk = lo <= hi ? std::clamp(v[k], lo, hi) : std::clamp(v[k], 0.0, vmax);
    a_prev = (vk - v_prev) / span;
    v_prev = v[k] = vk;
  }

  // 2. Waypoints along the candidate's own directions at the new speeds.
  Trajectory projected;
  Vec2 p = Vec2::Zero();
  for (int k = 0; k < n; ++k) {
    p += v[k] * dt * Vec2(std::cos(heading[k]), std::sin(heading[k]));
    projected.p_E[k] = p;
  }
  if (!gate.CheckKinematics(projected, current_speed_mps).passed) return out;
  return {projected, true};
}

}  // namespace occloop
