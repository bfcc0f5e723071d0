#include "planner/trajectory_projection.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/geometry.h"

namespace occloop {
namespace {


/// The largest turn between segments of lengths l0 and l1 whose three-point
/// curvature (the gate's: 2 sin(turn) / |chord over both|) stays within kappa_max.
double MaxTurn(double l0, double l1, double kappa_max) {
  auto kappa = [&](double turn) {
    const double chord = std::sqrt(l0 * l0 + l1 * l1 + 2.0 * l0 * l1 * std::cos(turn));
    return chord > 1e-12 ? 2.0 * std::sin(turn) / chord : 1e300;
  };
  if (kappa(0.5 * kPi) <= kappa_max) return 0.5 * kPi;
  double lo = 0.0, hi = 0.5 * kPi;  // kappa grows with the turn on [0, pi/2]
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (kappa(mid) <= kappa_max ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

ProjectionResult ProjectToKinematicLimits(const Trajectory& candidate, double current_speed_mps, const GateConfig& limits) {
  const SafetyGate gate(limits);  // validates limits
  ProjectionResult out{candidate, false};
  if (!candidate.AllFinite() || gate.CheckKinematics(candidate, current_speed_mps).passed) return out;

  const double dt = kKeyframeDt_s, m = kProjectionMargin;
  const double accel = m * limits.max_accel_mps2, decel = m * limits.max_decel_mps2, jerk = m * limits.max_jerk_mps3;
  const double vmax = m * limits.max_speed_mps, kappa_max = m * limits.max_curvature_per_m;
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

  // 2. Headings: each turn within the curvature the new lengths allow.
  const double min_seg = limits.min_segment_for_curvature_m;
  double h_prev = 0.0;
  for (int k = 0; k < n; ++k) {
    const double l1 = v[k] * dt;
    double turn = WrapAngle(heading[k] - h_prev);
    if (k == 0) {
      // The gate's curvature at the origin: 2 |y_1| / l_1^2 = 2 sin(turn) / l_1.
      if (l1 >= min_seg) {
        const double max_turn = std::asin(std::min(1.0, 0.5 * kappa_max * l1));
        turn = std::clamp(turn, -max_turn, max_turn);
      }
    } else {
      const double l0 = v[k - 1] * dt;
      if (l0 >= min_seg && l1 >= min_seg) {
        const double max_turn = MaxTurn(l0, l1, kappa_max);
        turn = std::clamp(turn, -max_turn, max_turn);
      }
    }
    heading[k] = h_prev + turn;
    h_prev = heading[k];
  }

  // 3. Waypoints from the new speeds and headings.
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
