#include "planner/safety_gate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fixtures/planner_scenes.h"

namespace occloop {
namespace {
using testing::Agent;
using testing::EgoAt;
using testing::Fill;
using testing::FreeForecast;
using testing::GroundBox;
using testing::Input;
using testing::StraightRoad;

constexpr uint8_t kCar = static_cast<uint8_t>(Occ3dClass::kCar);
// Voxel column i spans x in [-40 + 0.4 i, -40 + 0.4 (i + 1)]: i = 137 -> [14.8, 15.2].
constexpr int kI15 = 137;
// Column j = 100 -> y in [0.0, 0.4].
constexpr int kJ0 = 100;

struct Scene {
  StaticMap map = StraightRoad(2);
  Perceived perceived;
  EgoState ego = EgoAt(Pose2(0, 0, 0), 10.0);
  PlannerInput input() const { return Input(ego, &perceived, &map); }
};

TEST(SafetyGate, AcceptsAFreeTrajectory) {
  Scene s;
  s.perceived.occupancy = FreeForecast(s.ego.X_WE, 0.0);
  SafetyGate gate;
  gate.Prepare(s.input());
  const GateResult r = gate.Check(ConstantVelocityTrajectory(10.0));
  EXPECT_TRUE(r.accepted) << r.reason << " " << r.occupancy.detail << r.agents.detail << r.drivable.detail
                          << r.kinematics.detail;
  EXPECT_EQ(r.reason, "");
  EXPECT_EQ(r.first_failure_s, -1.0);
  EXPECT_TRUE(r.occupancy.passed && r.agents.passed && r.drivable.passed && r.kinematics.passed);
  EXPECT_EQ(gate.height_maps().size(), 4u);
}

TEST(SafetyGate, RejectsATrajectoryThroughAnOccupiedVoxel) {
  Scene s;
  s.perceived.occupancy = FreeForecast(s.ego.X_WE, 0.0);
  for (auto& g : s.perceived.occupancy->grids) Fill(&g, kI15, kJ0, 3, 3, kCar);  // one voxel, z in [0.2, 0.6]
  SafetyGate gate;
  gate.Prepare(s.input());
  const GateResult r = gate.Check(ConstantVelocityTrajectory(10.0));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "collision");
  // Front bumper (rear axle + 2.542 m) reaches x = 14.8 at tau = 1.2258 s: first sample 1.3 s.
  EXPECT_NEAR(r.first_failure_s, 1.3, 1e-9);
  EXPECT_FALSE(r.occupancy.passed);
  EXPECT_NE(r.occupancy.detail.find("i=137, j=100"), std::string::npos) << r.occupancy.detail;
  EXPECT_TRUE(r.agents.passed);
  EXPECT_TRUE(r.drivable.passed);

  // A trajectory that stops 2 m before the voxel is accepted.
  // Rear axle at rest at x = 10: front at 12.542 < 14.8.
  Trajectory stop;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    const double tau = std::min(0.5 * (k + 1), 2.0);
    stop.p_E[k] = Vec2(10.0 * tau - 2.5 * tau * tau, 0.0);
  }
  const GateResult r2 = gate.Check(stop);
  EXPECT_TRUE(r2.accepted) << r2.reason << " " << r2.occupancy.detail << r2.kinematics.detail;
}

TEST(SafetyGate, GroundClassesAndOverhangsDoNotBlock) {
  Scene s;
  s.perceived.occupancy = FreeForecast(s.ego.X_WE, 0.0);
  for (auto& g : s.perceived.occupancy->grids) {
    for (int i = 0; i < 200; ++i) {
      for (int j = 0; j < 200; ++j) Fill(&g, i, j, 0, 2, static_cast<uint8_t>(Occ3dClass::kDriveableSurface));
    }
    // Vegetation canopy at z >= 1.8 m (k >= 7) over the lane: above the 1.6 m ego.
    for (int i = 100; i < 200; ++i) Fill(&g, i, kJ0, 7, 10, static_cast<uint8_t>(Occ3dClass::kVegetation));
  }
  SafetyGate gate;
  gate.Prepare(s.input());
  EXPECT_TRUE(gate.Check(ConstantVelocityTrajectory(10.0)).accepted);
  // Lower the canopy to k = 6 (z in [1.4, 1.8]): it now overlaps the ego's 1.6 m.
  for (auto& g : s.perceived.occupancy->grids) Fill(&g, 120, kJ0, 6, 6, static_cast<uint8_t>(Occ3dClass::kVegetation));
  gate.Prepare(s.input());
  EXPECT_EQ(gate.Check(ConstantVelocityTrajectory(10.0)).reason, "collision");
}

TEST(SafetyGate, UsesTheGridNearestInTime) {
  Scene s;
  s.perceived.occupancy = FreeForecast(s.ego.X_WE, 0.0);
  // Occupied only in the +3 s forecast, at x = 15 m.
  Fill(&s.perceived.occupancy->grids[3], kI15, kJ0, 3, 3, kCar);
  SafetyGate gate;
  gate.Prepare(s.input());
  // At 10 m/s the ego covers x = 15 between tau 1.23 and 1.68 s: grids +1 s / +2 s, free.
  EXPECT_TRUE(gate.Check(ConstantVelocityTrajectory(10.0)).accepted);
  // At 5 m/s it is over x = 15 from tau 2.45 to 3.0 s: the +3 s grid applies from tau 2.6 s.
  const GateResult r = gate.Check(ConstantVelocityTrajectory(5.0));
  // (the first sample 0.1 s also fails kinematics: 10 -> 5 m/s in 0.25 s is -20 m/s^2)
  EXPECT_EQ(r.reason, "collision");
  EXPECT_NEAR(r.occupancy.first_failure_s, 2.6, 1e-9);
  EXPECT_NE(r.occupancy.detail.find("t+3.0 s"), std::string::npos) << r.occupancy.detail;
}

// A camera model's guess under the ego itself (the cameras do not see there)
// does not block in the grid of the decision's time; the same voxels in a
// later grid, and next to the ego, still do.
TEST(SafetyGate, TheEgosOwnFootprintNowIsNotAnObstacle) {
  Scene s;
  s.ego = EgoAt(Pose2(0, 0, 0), 0.0);  // standing: every sample is over the footprint of now
  s.perceived.occupancy = FreeForecast(s.ego.X_WE, 0.0);
  // The ego box spans x in [-1.542, 2.542]: columns i = 96..106; y in [-0.925, 0.925]: j = 97..102.
  Fill(&s.perceived.occupancy->grids[0], 102, kJ0, 3, 4, kCar);
  Trajectory stay;
  for (auto& p : stay.p_E) p = Vec2(0, 0);
  SafetyGate gate;
  gate.Prepare(s.input());
  const GateResult r = gate.Check(stay);
  EXPECT_TRUE(r.accepted) << r.reason << " " << r.occupancy.detail;
  EXPECT_FALSE(gate.height_maps()[0].blocked(102, kJ0));
  EXPECT_EQ(gate.CheckPose(s.ego.X_WE, 0.0), PoseVerdict::kFree);  // the fallback's start pose
  // Off: the same guess blocks at once.
  GateConfig off;
  off.clear_own_footprint_now = false;
  SafetyGate strict(off);
  strict.Prepare(s.input());
  const GateResult r_off = strict.Check(stay);
  EXPECT_EQ(r_off.reason, "collision");
  EXPECT_NEAR(r_off.occupancy.first_failure_s, 0.1, 1e-9);
  // In the +1 s grid the same cell is a predicted obstacle where the ego will be: rejected.
  Fill(&s.perceived.occupancy->grids[1], 102, kJ0, 3, 4, kCar);
  gate.Prepare(s.input());
  const GateResult r1 = gate.Check(stay);
  EXPECT_EQ(r1.reason, "collision");
  EXPECT_NE(r1.occupancy.detail.find("t+1.0 s"), std::string::npos) << r1.occupancy.detail;
  // Just outside the footprint (x in [4.4, 4.8], i = 111) it stays an obstacle, now and later.
  s.perceived.occupancy = FreeForecast(s.ego.X_WE, 0.0);
  for (auto& g : s.perceived.occupancy->grids) Fill(&g, 111, kJ0, 3, 4, kCar);
  gate.Prepare(s.input());
  EXPECT_TRUE(gate.height_maps()[0].blocked(111, kJ0));
  EXPECT_TRUE(gate.Check(stay).accepted);
  Trajectory creep;
  for (int k = 0; k < kHorizonWaypoints; ++k) creep.p_E[k] = Vec2(1.0 * (k + 1), 0.0);
  EXPECT_EQ(gate.Check(creep).reason, "collision");
}

TEST(SafetyGate, RejectsCollisionWithAStoppedAgentAndAcceptsAMatchingLead) {
  Scene s;
  s.perceived.agents = {Agent("lead", GroundBox(20, 0, 0, 4.5, 1.9), Vec2::Zero())};
  SafetyGate gate;
  gate.Prepare(s.input());
  const GateResult r = gate.Check(ConstantVelocityTrajectory(10.0));
  EXPECT_EQ(r.reason, "collision");
  // Lead rear at x = 17.75; ego front 2.542 ahead of the rear axle: tau = 1.5208 -> 1.6 s.
  EXPECT_NEAR(r.first_failure_s, 1.6, 1e-9);
  EXPECT_EQ(r.agents.detail, "agent lead");
  EXPECT_TRUE(r.occupancy.passed);

  s.perceived.agents = {Agent("lead", GroundBox(20, 0, 0, 4.5, 1.9), Vec2(10.0, 0.0))};
  gate.Prepare(s.input());
  EXPECT_TRUE(gate.Check(ConstantVelocityTrajectory(10.0)).accepted);
}

TEST(SafetyGate, StaticPropsBlock) {
  Scene s;
  s.map = StraightRoad(2, {{"cone1", Occ3dClass::kTrafficCone, GroundBox(12, 0.5, 0, 0.4, 0.4, 0.7)}});
  SafetyGate gate;
  gate.Prepare(s.input());
  const GateResult r = gate.Check(ConstantVelocityTrajectory(10.0));
  EXPECT_EQ(r.reason, "collision");
  EXPECT_EQ(r.agents.detail, "prop cone1");
}

TEST(SafetyGate, RejectsLeavingTheDrivableArea) {
  Scene s;
  s.map = StraightRoad(1);
  SafetyGate gate;
  gate.Prepare(s.input());
  // 10 m/s at 0.3 rad/s: lateral y(tau) = r (1 - cos(w tau)), r = 33.3 m.
  const GateResult r = gate.Check(ConstantVelocityTrajectory(10.0, 0.3));
  EXPECT_EQ(r.reason, "offroad");
  EXPECT_FALSE(r.drivable.passed);
  EXPECT_GT(r.first_failure_s, 0.0);
  EXPECT_NE(r.drivable.detail.find("not drivable"), std::string::npos);
  // 0.05 rad/s on a two-lane road: r = 200 m, y(3 s) = 2.24 m, heading 0.15 rad;
  // front-left corner at y = 2.24 + 2.542 sin 0.15 + 0.925 cos 0.15 = 3.53 < 4.8.
  s.map = StraightRoad(2);
  gate.Prepare(s.input());
  EXPECT_TRUE(gate.Check(ConstantVelocityTrajectory(10.0, 0.05)).accepted);
}

TEST(SafetyGate, RejectsKinematicallyInfeasibleTrajectories) {
  Scene s;
  s.ego = EgoAt(Pose2(0, 0, 0), 5.0);
  GateConfig config;
  config.check_drivable = false;  // the kink and the arc leave the road; only kinematics here
  SafetyGate gate(config);
  gate.Prepare(s.input());
  // 5 -> 15 m/s in the first half second: acceleration (15 - 5) / 0.25 = 40 m/s^2.
  GateResult r = gate.Check(ConstantVelocityTrajectory(15.0));
  EXPECT_EQ(r.reason, "infeasible");
  EXPECT_NE(r.kinematics.detail.find("acceleration"), std::string::npos) << r.kinematics.detail;
  // A 90 degree kink at 5 m/s: curvature at the corner is far beyond 0.2 /m.
  Trajectory kink;
  for (int k = 0; k < kHorizonWaypoints; ++k) kink.p_E[k] = k < 2 ? Vec2(2.5 * (k + 1), 0) : Vec2(5.0, 2.5 * (k - 1));
  r = gate.Check(kink);
  EXPECT_EQ(r.reason, "infeasible");
  EXPECT_NE(r.kinematics.detail.find("curvature"), std::string::npos) << r.kinematics.detail;
  // An arc of curvature 0.1 /m (5 m/s at 0.5 rad/s) is feasible.
  EXPECT_TRUE(gate.Check(ConstantVelocityTrajectory(5.0, 0.5)).accepted);
}

TEST(SafetyGate, NanAndPriority) {
  Scene s;
  SafetyGate gate;
  gate.Prepare(s.input());
  Trajectory t = ConstantVelocityTrajectory(10.0);
  t.p_E[4].y() = std::nan("");
  GateResult r = gate.Check(t);
  EXPECT_EQ(r.reason, "nan");
  EXPECT_FALSE(r.accepted);
  // Off-road and into a stopped agent: collision wins.
  s.map = StraightRoad(1);
  // The agent sits where the ego box is at tau = 1 s on the 0.3 rad/s arc
  // (rear axle (9.85, 1.49), box centre (10.33, 1.64)); the ego leaves the
  // single lane before that.
  s.perceived.agents = {Agent("a", GroundBox(10.33, 1.64, 0.3, 4.5, 1.9), Vec2::Zero())};
  gate.Prepare(s.input());
  r = gate.Check(ConstantVelocityTrajectory(10.0, 0.3));
  EXPECT_EQ(r.reason, "collision");
  EXPECT_FALSE(r.drivable.passed);
}

TEST(SafetyGate, ContractViolations) {
  SafetyGate gate;
  EXPECT_THROW(gate.Check(ConstantVelocityTrajectory(1.0)), std::logic_error);
  PlannerInput in;
  EXPECT_THROW(gate.Prepare(in), std::invalid_argument);
  GateConfig bad;
  bad.max_jerk_mps3 = 0.0;
  try {
    SafetyGate g(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("GateConfig.max_jerk_mps3 must be > 0, got 0"), std::string::npos) << e.what();
  }
}

TEST(HeightMap, ColumnsAndRotatedFootprintsAreExact) {
  OccupancyGrid g = OccupancyGrid::Free(Pose2(100, 50, 0), 0.0);
  Fill(&g, 110, 100, 2, 4, kCar);                                              // z in [-0.2, 1.0]
  Fill(&g, 120, 100, 0, 1, static_cast<uint8_t>(Occ3dClass::kBarrier));       // z in [-1.0, -0.2]: below
  Fill(&g, 130, 100, 1, 2, static_cast<uint8_t>(Occ3dClass::kTerrain));      // ground class
  const HeightMap hm = HeightMap::Build(g, 0.0, 1.6);
  EXPECT_EQ(hm.lowest(110, 100), 2);
  EXPECT_EQ(hm.highest(110, 100), 4);
  EXPECT_TRUE(hm.blocked(110, 100));
  EXPECT_EQ(hm.lowest(120, 100), 0);
  EXPECT_FALSE(hm.blocked(120, 100));
  EXPECT_EQ(hm.lowest(130, 100), -1);
  EXPECT_FALSE(hm.blocked(130, 100));

  // Cell (110, 100) spans x in [4.0, 4.4], y in [0.0, 0.4] in the grid frame,
  // i.e. world x in [104.0, 104.4], y in [50.0, 50.4].
  // A unit square rotated 45 deg whose corner points at the cell's left face.
  const double h = std::sqrt(2.0) / 2.0;
  int i = -1, j = -1;
  EXPECT_TRUE(hm.FootprintBlocked(testing::GroundBox(104.0 - h + 0.01, 50.2, kPi / 4, 1, 1), &i, &j));
  EXPECT_EQ(i, 110);
  EXPECT_EQ(j, 100);
  EXPECT_FALSE(hm.FootprintBlocked(testing::GroundBox(104.0 - h - 0.01, 50.2, kPi / 4, 1, 1)));
  // Centre at distance d from the cell's corner (104, 50) along (-1, -1)/sqrt2:
  // the rotated square's face is 0.5 m from its centre along that diagonal, so it
  // overlaps the cell iff d <= 0.5, while its AABB (half 0.707) overlaps for d < 1.0.
  const double r2 = std::sqrt(2.0);
  EXPECT_FALSE(hm.FootprintBlocked(testing::GroundBox(104.0 - 0.55 / r2, 50.0 - 0.55 / r2, kPi / 4, 1, 1)));
  EXPECT_TRUE(hm.FootprintBlocked(testing::GroundBox(104.0 - 0.45 / r2, 50.0 - 0.45 / r2, kPi / 4, 1, 1)));
  // Outside the grid: unknown, free.
  EXPECT_FALSE(hm.FootprintBlocked(testing::GroundBox(200, 50, 0, 4, 2)));

  OccupancyGrid bad = g;
  bad.labels.resize(10);
  EXPECT_THROW(HeightMap::Build(bad, 0.0, 1.6), std::invalid_argument);
}

}  // namespace
}  // namespace occloop
