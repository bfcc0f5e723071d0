// Open-loop L2 and collision in both conventions (docs/metrics.md, "Open-loop planning").
#include "metrics/open_loop.h"

#include <gtest/gtest.h>

#include <cmath>

namespace occloop {
namespace {

Trajectory Traj(std::array<Vec2, 6> p) {
  Trajectory t;
  t.p_E = p;
  return t;
}

Trajectory Straight(double y = 0.0) {
  return Traj({Vec2(1, y), Vec2(2, y), Vec2(3, y), Vec2(4, y), Vec2(5, y), Vec2(6, y)});
}

AgentTrack StaticPedestrian(double x, double y, int from_keyframe = 0) {
  AgentTrack a;
  a.id = "ped";
  a.cls = Occ3dClass::kPedestrian;
  Box b;
  b.center = Vec3(x, y, 0.9);
  b.length = 0.6;
  b.width = 0.6;
  b.height = 1.8;
  for (int k = from_keyframe; k <= 6; ++k) a.box_E[k] = b;
  return a;
}

TEST(OpenLoopTest, TheTwoL2ConventionsDiffer) {
  OpenLoopAccumulator acc;
  OpenLoopSample s;
  s.gt = Straight();
  s.pred = Straight();
  for (int k = 0; k < 6; ++k) s.pred.p_E[k].y() = 0.1 * (k + 1);  // error 0.1 k at step k
  acc.Add(s);
  const OpenLoopMetrics m = acc.Finish();
  EXPECT_NEAR(m.l2_stp3_m[0], 0.15, 1e-12);  // mean(0.1, 0.2)
  EXPECT_NEAR(m.l2_at_m[0], 0.2, 1e-12);
  EXPECT_NEAR(m.l2_stp3_m[1], 0.25, 1e-12);  // mean(0.1 .. 0.4)
  EXPECT_NEAR(m.l2_at_m[1], 0.4, 1e-12);
  EXPECT_NEAR(m.l2_stp3_m[2], 0.35, 1e-12);
  EXPECT_NEAR(m.l2_at_m[2], 0.6, 1e-12);
  EXPECT_NEAR(m.Avg(m.l2_stp3_m), 0.25, 1e-12);
  EXPECT_EQ(m.collision_stp3_pct[2], 0.0);
  const nlohmann::json j = m.ToJson();
  EXPECT_EQ(j["l2_at_m_3s"], 0.6);
}

TEST(OpenLoopTest, UnrotatedStp3BoxDiffersFromExactOnATurn) {
  // A left turn ending northbound at (10, 10). ST-P3's ego box stays aligned
  // with x (it spans x in [8.458, 12.542] at the last waypoint), so it reaches
  // a pedestrian at (12, 10); the exact box, turned north, spans x in
  // [9.075, 10.925] and misses it.
  OpenLoopSample s;
  s.pred = Traj({Vec2(3, 0), Vec2(6, 0.5), Vec2(8.5, 2), Vec2(9.8, 4.5), Vec2(10, 7.5), Vec2(10, 10)});
  s.gt = Straight(-20.0);
  s.agents = {StaticPedestrian(12.0, 10.0, /*from_keyframe=*/5)};
  const auto stp3 = Stp3CollisionSteps(s.pred, s.agents);
  const auto exact = ExactCollisionSteps(s.pred, s.agents);
  for (int k = 0; k < 5; ++k) {
    EXPECT_FALSE(stp3[k]) << k;
    EXPECT_FALSE(exact[k]) << k;
  }
  EXPECT_TRUE(stp3[5]);
  EXPECT_FALSE(exact[5]);
  OpenLoopAccumulator acc;
  acc.Add(s);
  const OpenLoopMetrics m = acc.Finish();
  EXPECT_EQ(m.collision_stp3_pct[0], 0.0);
  EXPECT_EQ(m.collision_stp3_pct[1], 0.0);
  EXPECT_NEAR(m.collision_stp3_pct[2], 100.0 / 6.0, 1e-9);  // 1 of steps 1..6
  EXPECT_EQ(m.collision_exact_pct[2], 0.0);
}

TEST(OpenLoopTest, BothConventionsSeeAnObstacleAhead) {
  // A pedestrian at x = 4.5 (x in [4.2, 4.8]) from keyframe t + 0.5 s on. The
  // ego box front is 2.542 m ahead of the waypoint, so waypoints x >= 2 reach
  // it; waypoint 1 (box up to x = 3.542) does not. The exact check skips the
  // first interval: the pedestrian is not known at t.
  OpenLoopSample s;
  s.pred = Straight();
  s.gt = Straight(-20.0);
  s.agents = {StaticPedestrian(4.5, 0.0, 1)};
  const auto stp3 = Stp3CollisionSteps(s.pred, s.agents);
  const auto exact = ExactCollisionSteps(s.pred, s.agents);
  EXPECT_FALSE(stp3[0]);
  EXPECT_FALSE(exact[0]);
  for (int k = 1; k < 6; ++k) {
    EXPECT_TRUE(stp3[k]) << k;
    EXPECT_TRUE(exact[k]) << k;
  }
  OpenLoopAccumulator acc;
  acc.Add(s);
  const OpenLoopMetrics m = acc.Finish();
  EXPECT_NEAR(m.collision_stp3_pct[0], 50.0, 1e-9);
  EXPECT_NEAR(m.collision_exact_pct[2], 500.0 / 6.0, 1e-9);
}

TEST(OpenLoopTest, StepsWhereTheGroundTruthCollidesAreLeftOut) {
  OpenLoopSample s;
  s.pred = Straight();
  s.gt = Straight();  // drives through the pedestrian too
  s.agents = {StaticPedestrian(4.5, 0.0, 2)};
  OpenLoopAccumulator acc;
  acc.Add(s);
  OpenLoopSample clear = s;
  clear.agents.clear();
  acc.Add(clear);
  const OpenLoopMetrics m = acc.Finish();
  EXPECT_EQ(m.samples, 2);
  EXPECT_EQ(m.collision_stp3_pct[2], 0.0);
  EXPECT_EQ(m.collision_exact_pct[2], 0.0);
  // Static classes are not in the protocol's vehicle + pedestrian layer.
  OpenLoopSample cone = s;
  cone.gt = Straight(-20.0);
  cone.agents[0].cls = Occ3dClass::kTrafficCone;
  EXPECT_FALSE(Stp3CollisionSteps(cone.pred, cone.agents)[3]);
  Trajectory bad = Straight();
  bad.p_E[2].x() = std::nan("");
  OpenLoopSample b = s;
  b.pred = bad;
  EXPECT_THROW(acc.Add(b), std::invalid_argument);
}

}  // namespace
}  // namespace occloop
