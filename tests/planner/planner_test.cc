#include "planner/planner.h"

#include <gtest/gtest.h>

#include "planner/gated_planner.h"
#include "fixtures/planner_scenes.h"

namespace occloop {
namespace {

TEST(PlannerRegistry, NamesAndUnknownName) {
  EXPECT_EQ(PlannerNames(),
            (std::vector<std::string>{"constant-velocity", "idm", "constant-velocity+gate", "idm+gate"}));
  for (const std::string& n : PlannerNames()) EXPECT_EQ(MakePlanner(n)->name(), n);
  EXPECT_NE(dynamic_cast<GatedPlanner*>(MakePlanner("idm+gate").get()), nullptr);
  EXPECT_EQ(dynamic_cast<GatedPlanner*>(MakePlanner("idm").get()), nullptr);
  try {
    MakePlanner("rrt");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown planner 'rrt'; known planners: constant-velocity, idm, constant-velocity+gate, idm+gate");
  }
  EXPECT_THROW(MakePlanner("+gate"), std::invalid_argument);
  EXPECT_THROW(MakePlanner("expert+gate"), std::invalid_argument);
}

TEST(ConstantVelocityPlanner, HoldsSpeedAndYawRate) {
  const StaticMap map = testing::StraightRoad(1);
  EgoState ego = testing::EgoAt(Pose2(3, 0, 0), 8.0);
  ego.yaw_rate_rps = 0.2;
  ConstantVelocityPlanner p;
  const PlanResult r = p.Plan(testing::Input(ego, nullptr, &map));
  EXPECT_FALSE(r.gate.has_value()) << "an ungated planner";
  const Trajectory& t = r.trajectory;
  const Trajectory expected = ConstantVelocityTrajectory(8.0, 0.2);
  for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_EQ(t.p_E[k], expected.p_E[k]);
  PlannerInput no_map;
  EXPECT_THROW(p.Plan(no_map), std::invalid_argument);
}

TEST(OraclePerception, ReportsTheWorldsAgentsAsIs) {
  WorldState w;
  w.t_s = 4.5;
  w.agents = {testing::Agent("b", testing::GroundBox(1, 2, 0.3, 4, 2), Vec2(1, 0)),
              testing::Agent("p", testing::GroundBox(5, 6, 0, 0.5, 0.5, 1.8), Vec2(0, 1))};
  OraclePerception oracle;
  const Perceived p = oracle.Perceive(w, StaticMap());
  EXPECT_EQ(oracle.name(), "oracle");
  EXPECT_EQ(p.t_s, 4.5);
  ASSERT_EQ(p.agents.size(), 2u);
  EXPECT_EQ(p.agents[1].id, "p");
  EXPECT_EQ(p.agents[0].box_W.center, w.agents[0].box_W.center);
  EXPECT_FALSE(p.occupancy.has_value());
}

}  // namespace
}  // namespace occloop
