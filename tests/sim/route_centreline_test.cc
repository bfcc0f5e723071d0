// The ego route centreline where the route needs a lane change: it follows
// the lane the ego is on, changes smoothly to the lane that continues, and
// never jumps back or sideways.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/static_map_builder.h"
#include "sim/traffic_sim.h"
#include "tests/sim/sim_test_util.h"

namespace occloop {
namespace {

// y of the polyline where it crosses x (first crossing, linear between points).
double YAtX(const Polyline2& line, double x) {
  const auto& p = line.points();
  for (size_t i = 1; i < p.size(); ++i) {
    if ((p[i - 1].x() - x) * (p[i].x() - x) <= 0 && p[i].x() != p[i - 1].x()) {
      const double u = (x - p[i - 1].x()) / (p[i].x() - p[i - 1].x());
      return p[i - 1].y() + u * (p[i].y() - p[i - 1].y());
    }
  }
  return std::nan("");
}

// Two parallel straight lanes 3.2 m apart, 100 m long; change over 20..45 m.
TEST(LaneChangeCentreline, FollowsBlendsSmoothlyAndEndsOnTheTargetLane) {
  const std::vector<Vec2> from = {{0, 0}, {50, 0}, {100, 0}};
  const std::vector<Vec2> to = {{0, 3.2}, {100, 3.2}};
  const Polyline2 line(LaneChangeCentreline(from, to, 20.0, 45.0));
  // 100 m plus the change's extra length: 25 m * (0.768^2 / 2) * (1/30) = 0.246 m
  // (slope 0.128 * 6u(1-u)), less a little for the 2 m chords.
  EXPECT_NEAR(line.length_m(), 100.246, 0.01);
  EXPECT_NEAR(line.PointAt(0.0).y(), 0.0, 1e-9);
  EXPECT_NEAR(YAtX(line, 19.9), 0.0, 1e-9);
  // Smoothstep 3u^2 - 2u^3: half the offset halfway (32.5 m), 5/32 of it a
  // quarter of the way (26.25 m); points every 2 m, so chords: 1 cm slack.
  EXPECT_NEAR(YAtX(line, 32.5), 1.6, 0.01);
  EXPECT_NEAR(YAtX(line, 26.25), 3.2 * 5.0 / 32.0, 0.01);
  EXPECT_NEAR(YAtX(line, 45.1), 3.2, 1e-9);
  EXPECT_NEAR(line.PointAt(line.length_m()).y(), 3.2, 1e-9);
  EXPECT_NEAR(line.PointAt(line.length_m()).x(), 100.0, 1e-9);
  // Forward and gentle: x increases, the lateral slope stays below smoothstep's
  // maximum 1.5 * 3.2 m / 25 m = 0.192.
  const auto& p = line.points();
  for (size_t i = 1; i < p.size(); ++i) {
    const Vec2 d = p[i] - p[i - 1];
    ASSERT_GT(d.x(), 0.0) << i;
    EXPECT_LE(d.y() / d.x(), 0.192 + 1e-3) << i;
    EXPECT_GE(d.y(), -1e-9) << i;
  }
}

TEST(LaneChangeCentreline, DegenerateShapeThrows) {
  EXPECT_THROW(LaneChangeCentreline({{1, 1}, {1, 1}}, {{0, 0}, {5, 0}}, 0, 1), std::invalid_argument);
}

// Ego on lane 0 of A0B0 (at 10 m), route turning left into B0B1, which only
// lane 1 does: the route centreline stays on lane 0 (y = -4.8) until 20 m,
// changes to lane 1 (y = -1.6) by 45 m and turns left from there.
TEST(RouteCentreline, LeftTurnFromTheWrongLaneChangesLanesEarlyAndSmoothly) {
  SimSetup s;
  s.scenario_file = "tests/sim/turn_scenario.yaml";
  s.net_file = testing::TurnNet();
  s.duration_s = 1.0;
  s.ego.route_edges = {"A0B0", "B0B1"};
  s.ego.depart_pos_m = 10.0;
  s.ego.depart_speed_mps = 5.0;
  s.ego.depart_lane = "0";
  auto sim = TrafficSim::Start(s);
  const Polyline2& route = sim->static_map().route_W();
  ASSERT_FALSE(route.empty());
  // Lanes start at x = 6.4: the change runs over x 26.4 .. 51.4.
  EXPECT_NEAR(route.PointAt(0.0).y(), -4.8, 1e-6);
  EXPECT_NEAR(YAtX(route, 26.3), -4.8, 1e-6);
  EXPECT_NEAR(YAtX(route, 38.9), -3.2, 0.01);
  EXPECT_NEAR(YAtX(route, 51.5), -1.6, 1e-6);
  EXPECT_NEAR(YAtX(route, 185.0), -1.6, 1e-6);
  // It ends going north on B0B1; no part of it runs backwards or jumps:
  // consecutive points are at most 2 m + the internal lane's spacing apart
  // and, on A0B0, x never decreases.
  const auto& p = route.points();
  EXPECT_GT(p.back().y(), 150.0);
  for (size_t i = 1; i < p.size(); ++i) {
    if (p[i].y() < -1.0) {
      EXPECT_GT(p[i].x(), p[i - 1].x()) << i;
      const Vec2 d = p[i] - p[i - 1];
      EXPECT_LE(std::abs(d.y()) / d.x(), 0.192 + 1e-3) << i;
    }
  }
  // One edge, a junction and one edge: the length of a path without detours.
  const double a0b0 = 183.2;
  EXPECT_LT(route.length_m(), a0b0 + 20.0 + 183.2 + 1.0);
  EXPECT_GT(route.length_m(), a0b0 + 183.2);
}

}  // namespace
}  // namespace occloop
