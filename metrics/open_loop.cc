#include "metrics/open_loop.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/time_base.h"
#include "metrics/json_number.h"
#include "planner/collision.h"

namespace occloop {

using metrics_json::Num;

namespace {

constexpr int kBev = 200;
constexpr double kBevRes_m = 0.5;
constexpr double kBevMin_m = -50.0;

/// ST-P3's pixel coordinates in our ego frame (x forward, y left). OccWorld's
/// lidar frame has x_l = -y (right), y_l = x (forward); its image row grows
/// backwards and its column to the right.
struct Cell {
  int row, col;
};

/// np.round (half to even) of a polygon vertex in (col, row) cell units.
Vec2 VertexColRow(const Vec2& p_E) {
  const double col = (-p_E.y() - kBevMin_m) / kBevRes_m;  // (x_l + 50) / 0.5
  const double row = (-p_E.x() - kBevMin_m) / kBevRes_m;  // (50 - y_l) / 0.5
  return {std::nearbyint(col), std::nearbyint(row)};
}

/// Whether the integer point (col, row) lies in the closed convex polygon.
bool InClosedConvex(const std::array<Vec2, 4>& poly, double col, double row) {
  double sign = 0.0;
  for (int i = 0; i < 4; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % 4];
    const double cross = (b.x() - a.x()) * (row - a.y()) - (b.y() - a.y()) * (col - a.x());
    if (cross == 0.0) continue;
    if (sign == 0.0) sign = cross;
    else if ((cross > 0) != (sign > 0)) return false;
  }
  if (sign != 0.0) return true;
  // Degenerate (all vertices rounded onto one line or point): on the segment hull.
  double c0 = poly[0].x(), c1 = c0, r0 = poly[0].y(), r1 = r0;
  for (const Vec2& v : poly) { c0 = std::min(c0, v.x()); c1 = std::max(c1, v.x()); r0 = std::min(r0, v.y()); r1 = std::max(r1, v.y()); }
  return col >= c0 && col <= c1 && row >= r0 && row <= r1;
}

/// The ego footprint cells (fwd index, lateral index) of ST-P3's skimage polygon.
const std::vector<std::pair<int, int>>& EgoFootprintCells() {
  static const std::vector<std::pair<int, int>> cells = [] {
    // (pts - bx) / dx with bx = -49.75: forward from -L/2 + 0.5 to L/2 + 0.5, lateral +-W/2.
    const double f0 = (-kEgoLength_m / 2 + kEgoRearAxleToCenter_m + 49.75) / kBevRes_m;
    const double f1 = (kEgoLength_m / 2 + kEgoRearAxleToCenter_m + 49.75) / kBevRes_m;
    const double q0 = (-kEgoWidth_m / 2 + 49.75) / kBevRes_m, q1 = (kEgoWidth_m / 2 + 49.75) / kBevRes_m;
    std::vector<std::pair<int, int>> out;
    for (int f = static_cast<int>(std::ceil(f0)); f < f1; ++f) {
      for (int q = static_cast<int>(std::ceil(q0)); q < q1; ++q) {
        if (f > f0 && q > q0) out.emplace_back(f, q);
      }
    }
    return out;
  }();
  return cells;
}

bool Stp3StepCollides(const Vec2& waypoint_E, const std::vector<std::array<Vec2, 4>>& polys) {
  if (polys.empty()) return false;
  for (const auto& [f, q] : EgoFootprintCells()) {
    // trajs_ = [fwd, right] / dx + rc; r = int(200 - fwd_idx), c = int(right_idx); clipped.
    const double fwd_idx = waypoint_E.x() / kBevRes_m + f;
    const double right_idx = -waypoint_E.y() / kBevRes_m + q;
    int r = static_cast<int>(kBev - fwd_idx);
    int c = static_cast<int>(right_idx);
    r = std::clamp(r, 0, kBev - 1);
    c = std::clamp(c, 0, kBev - 1);
    for (const auto& poly : polys) {
      if (InClosedConvex(poly, c, r)) return true;
    }
  }
  return false;
}

Box InterpolateBox(const Box& a, const Box& b, double s) {
  Box out = a;
  out.center = a.center + s * (b.center - a.center);
  out.yaw = WrapAngle(a.yaw + s * WrapAngle(b.yaw - a.yaw));
  out.length = a.length + s * (b.length - a.length);
  out.width = a.width + s * (b.width - a.width);
  out.height = a.height + s * (b.height - a.height);
  return out;
}

/// Planar test box (one z slab, as the closed-loop metrics).
Box Flat(Box b) {
  b.center.z() = 0.0;
  b.height = 1.0;
  return b;
}

void CheckFinite(const Trajectory& t, const char* what) {
  if (!t.AllFinite()) throw std::invalid_argument(std::string("OpenLoopAccumulator::Add: ") + what + " is not finite: " + t.DebugString());
}

}  // namespace

std::array<bool, kHorizonWaypoints> Stp3CollisionSteps(const Trajectory& traj, const std::vector<AgentTrack>& agents) {
  std::array<bool, kHorizonWaypoints> out{};
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    std::vector<std::array<Vec2, 4>> polys;
    for (const AgentTrack& a : agents) {
      if (!IsDynamicClass(a.cls) || !a.box_E[k + 1]) continue;
      std::array<Vec2, 4> poly;
      const auto corners = a.box_E[k + 1]->Corners2();
      for (int i = 0; i < 4; ++i) poly[i] = VertexColRow(corners[i]);
      polys.push_back(poly);
    }
    out[k] = Stp3StepCollides(traj.p_E[k], polys);
  }
  return out;
}

std::array<bool, kHorizonWaypoints> ExactCollisionSteps(const Trajectory& traj, const std::vector<AgentTrack>& agents) {
  std::array<bool, kHorizonWaypoints> out{};
  double heading = 0.0;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    const Vec2 a = k == 0 ? Vec2::Zero() : traj.p_E[k - 1];
    const Vec2 d = traj.p_E[k] - a;
    if (d.norm() > 1e-3) heading = std::atan2(d.y(), d.x());
    for (int sub = 1; sub <= kStepsPerKeyframe && !out[k]; ++sub) {
      const double s = static_cast<double>(sub) / kStepsPerKeyframe;
      const Vec2 p = a + s * d;
      const Box ego = Flat(EgoBox(Pose2(p.x(), p.y(), heading)));
      for (const AgentTrack& ag : agents) {
        if (!IsDynamicClass(ag.cls) || !ag.box_E[k] || !ag.box_E[k + 1]) continue;
        if (BoxesCollide(ego, Flat(InterpolateBox(*ag.box_E[k], *ag.box_E[k + 1], s)))) {
          out[k] = true;
          break;
        }
      }
    }
  }
  return out;
}

void OpenLoopAccumulator::Add(const OpenLoopSample& sample) {
  CheckFinite(sample.pred, "pred");
  CheckFinite(sample.gt, "gt");
  for (int k = 0; k < kHorizonWaypoints; ++k) l2_sum_[k] += (sample.pred.p_E[k] - sample.gt.p_E[k]).norm();
  const auto gt_stp3 = Stp3CollisionSteps(sample.gt, sample.agents);
  const auto pred_stp3 = Stp3CollisionSteps(sample.pred, sample.agents);
  const auto gt_exact = ExactCollisionSteps(sample.gt, sample.agents);
  const auto pred_exact = ExactCollisionSteps(sample.pred, sample.agents);
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    if (!gt_stp3[k] && pred_stp3[k]) coll_stp3_sum_[k] += 1.0;
    if (!gt_exact[k] && pred_exact[k]) coll_exact_sum_[k] += 1.0;
  }
  ++samples_;
}

OpenLoopMetrics OpenLoopAccumulator::Finish() const {
  OpenLoopMetrics m;
  m.samples = samples_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int h = 0; h < 3; ++h) {
    const int steps = 2 * (h + 1);
    if (samples_ == 0) {
      m.l2_stp3_m[h] = m.l2_at_m[h] = m.collision_stp3_pct[h] = m.collision_exact_pct[h] = nan;
      continue;
    }
    double l2 = 0, cs = 0, ce = 0;
    for (int k = 0; k < steps; ++k) {
      l2 += l2_sum_[k];
      cs += coll_stp3_sum_[k];
      ce += coll_exact_sum_[k];
    }
    m.l2_stp3_m[h] = l2 / steps / samples_;
    m.l2_at_m[h] = l2_sum_[steps - 1] / samples_;
    m.collision_stp3_pct[h] = 100.0 * cs / steps / samples_;
    m.collision_exact_pct[h] = 100.0 * ce / steps / samples_;
  }
  return m;
}

nlohmann::json OpenLoopMetrics::ToJson() const {
  nlohmann::json j;
  j["samples"] = samples;
  auto put = [&](const std::string& name, const std::array<double, 3>& v) {
    j[name + "_1s"] = Num(v[0]);
    j[name + "_2s"] = Num(v[1]);
    j[name + "_3s"] = Num(v[2]);
    j[name + "_avg"] = Num(Avg(v));
  };
  put("l2_stp3_m", l2_stp3_m);
  put("l2_at_m", l2_at_m);
  put("collision_stp3_pct", collision_stp3_pct);
  put("collision_exact_pct", collision_exact_pct);
  return j;
}

}  // namespace occloop
