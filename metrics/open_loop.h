// Open-loop planning metrics (docs/metrics.md, "Open-loop planning"): L2 and
// collision at 1/2/3 s, each in both conventions. Waypoints: 6 at 0.5 s in the
// ego frame at the sample time (x forward, y left, rear axle); horizon N s =
// steps 1..2N.
//
// - l2_stp3@N = mean over steps 1..2N of |p_hat_k - p_k|; l2_at@N = |p_hat_2N - p_2N|;
//   both averaged over samples (m).
// - collision_stp3@N (ST-P3 / OccWorld's PlanningMetric, in %): per step k a BEV
//   grid of 200 x 200 cells of 0.5 m over [-50, 50] m; the ground-truth vehicle
//   and pedestrian boxes of step k (IsDynamicClass) are filled as polygons with
//   vertices rounded to cell corners (as cv2.fillPoly on np.round'ed corners;
//   a cell is filled when its centre lies in the closed polygon); the ego
//   footprint is the 8 x 4 cells whose centres lie inside the 4.084 x 1.85 m box
//   centred 0.5 m ahead of the origin, NOT rotated, shifted by the waypoint
//   divided by 0.5 m and truncated to a cell (indices clipped to the grid). A
//   step collides when any footprint cell is filled. Steps where the
//   ground-truth trajectory collides the same way are left out of the numerator
//   (they count as no collision, as ST-P3's code does: the sum is divided by the
//   number of samples). Rate = mean over steps 1..2N of the per-step rate.
// - collision_exact@N: the same question with FCL: every 0.1 s along the
//   piecewise-linear trajectory (Trajectory::PositionAt), the ego box
//   (EgoBox) rotated to the direction of travel of the current segment, against
//   the agent boxes linearly interpolated between keyframes (an agent absent at
//   either keyframe is skipped in that interval); step k collides when any of
//   its five 0.1 s samples in (0.5 k - 0.5, 0.5 k] collides. Steps where the
//   ground truth collides exactly are left out in the same way; same averaging.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/box.h"
#include "core/occ3d.h"
#include "core/trajectory.h"

namespace occloop {

/// One ground-truth agent: its box (ego frame at the sample time) at t
/// (index 0) and at each future keyframe t + 0.5 k s (index k = 1..6).
struct AgentTrack {
  std::string id;
  Occ3dClass cls = Occ3dClass::kCar;
  std::array<std::optional<Box>, kHorizonWaypoints + 1> box_E;
};

struct OpenLoopSample {
  Trajectory pred;
  Trajectory gt;
  std::vector<AgentTrack> agents;
};

/// Per future step (0-based: index k is t + 0.5 (k + 1) s) collision flags.
std::array<bool, kHorizonWaypoints> Stp3CollisionSteps(const Trajectory& traj, const std::vector<AgentTrack>& agents);
std::array<bool, kHorizonWaypoints> ExactCollisionSteps(const Trajectory& traj, const std::vector<AgentTrack>& agents);

struct OpenLoopMetrics {
  int samples = 0;
  /// Index 0, 1, 2 = 1 s, 2 s, 3 s. NaN without samples.
  std::array<double, 3> l2_stp3_m{}, l2_at_m{}, collision_stp3_pct{}, collision_exact_pct{};
  double Avg(const std::array<double, 3>& v) const { return (v[0] + v[1] + v[2]) / 3.0; }
  /// {"samples", "l2_stp3_1s".."l2_stp3_avg", "l2_at_*", "collision_stp3_*", "collision_exact_*"}.
  nlohmann::json ToJson() const;
};

/// Streams samples: Add each, Finish at the end.
class OpenLoopAccumulator {
 public:
  /// @throws std::invalid_argument if a trajectory has a non-finite waypoint.
  void Add(const OpenLoopSample& sample);
  OpenLoopMetrics Finish() const;

 private:
  int samples_ = 0;
  std::array<double, kHorizonWaypoints> l2_sum_{};
  std::array<double, kHorizonWaypoints> coll_stp3_sum_{}, coll_exact_sum_{};
};

}  // namespace occloop
