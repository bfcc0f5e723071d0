#include "sim/traffic_sim.h"

#include <gtest/gtest.h>
#include <libsumo/libsumo.h>

#include <fstream>

#include "core/error.h"
#include "sim/sumo_frames.h"
#include "tests/sim/sim_test_util.h"

namespace occloop {
namespace {

using testing::LeadRoutes;
using testing::LineNet;
using testing::SimTestDir;

SimSetup LineSetup(bool expert = true) {
  SimSetup s;
  s.scenario_file = "tests/sim/line_scenario.yaml";
  s.net_file = LineNet();
  s.route_files = {LeadRoutes()};
  s.seed = 7;
  s.duration_s = 10.0;
  s.ego.route_edges = {"A0B0", "B0C0"};
  s.ego.depart_s = 0.0;
  s.ego.depart_pos_m = 10.0;
  s.ego.depart_speed_mps = 10.0;
  s.ego.depart_lane = "0";
  s.expert_drives_ego = expert;
  return s;
}

const AgentState* FindAgent(const WorldState& w, const std::string& id) {
  for (const auto& a : w.agents) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

TEST(TrafficSim, ExpertEgoAndLeadOnStraightEdgeHaveBoxCentresFromFrontBumper) {
  auto sim = TrafficSim::Start(LineSetup());
  const WorldState& w0 = sim->state();
  EXPECT_EQ(w0.step, 0);
  EXPECT_DOUBLE_EQ(w0.t_s, 0.0);
  EXPECT_EQ(w0.ego_lane_id, "A0B0_0");
  for (int i = 0; i < 20; ++i) sim->Step();
  const WorldState& w = sim->state();
  EXPECT_EQ(w.step, 20);
  EXPECT_NEAR(w.t_s, 2.0, 1e-9);
  // A0B0 runs along +x from x = 0, lane 0 centre at y = -4.8: the front bumper's
  // x equals the lane position, heading east (yaw 0).
  const double ego_front = libsumo::Vehicle::getLanePosition("ego");
  EXPECT_NEAR(w.ego.X_WE.x, ego_front - (kEgoRearAxleToCenter_m + kEgoLength_m / 2), 1e-6);
  EXPECT_NEAR(w.ego.X_WE.y, -4.8, 1e-6);
  EXPECT_NEAR(w.ego.X_WE.yaw, 0.0, 1e-9);
  EXPECT_NEAR(w.ego.box_W.center.x(), ego_front - kEgoLength_m / 2, 1e-6);
  EXPECT_NEAR(w.ego.v_WE.x(), w.ego.speed_mps, 1e-9);
  EXPECT_DOUBLE_EQ(libsumo::Vehicle::getLength("ego"), kEgoLength_m);
  EXPECT_DOUBLE_EQ(libsumo::Vehicle::getWidth("ego"), kEgoWidth_m);
  const AgentState* lead = FindAgent(w, "lead");
  ASSERT_NE(lead, nullptr);
  EXPECT_EQ(lead->cls, Occ3dClass::kCar);
  const double lead_front = libsumo::Vehicle::getLanePosition("lead");
  EXPECT_GT(lead_front, 60.0);
  EXPECT_NEAR(lead->box_W.center.x(), lead_front - 2.5, 1e-6);  // DEFAULT_VEHTYPE is 5 m long
  EXPECT_NEAR(lead->box_W.center.y(), -4.8, 1e-6);
  EXPECT_NEAR(lead->box_W.yaw, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(lead->box_W.length, 5.0);
  EXPECT_NEAR(lead->v_W.x(), lead->speed_mps, 1e-9);
  EXPECT_TRUE(sim->sim_warnings().empty());
}

TEST(TrafficSim, ExpertModeRefusesHarnessStepsAndViceVersa) {
  {
    auto sim = TrafficSim::Start(LineSetup(true));
    EXPECT_THROW(sim->StepWithEgo(Pose2(0, 0, 0), 1.0), std::logic_error);
  }
  auto sim = TrafficSim::Start(LineSetup(false));
  EXPECT_THROW(sim->Step(), std::logic_error);
}

TEST(TrafficSim, HarnessPlacesEgoWhereAskedOnAndOffTheRoad) {
  auto sim = TrafficSim::Start(LineSetup(false));
  const Pose2 start = sim->state().ego.X_WE;
  // Slightly off the lane centre and turned, then 30 m off the road.
  const std::vector<Pose2> poses = {Pose2(start.x + 1.0, -4.5, 0.05), Pose2(start.x + 2.0, -4.2, 0.1),
                                    Pose2(60.0, 30.0, 1.0)};
  double prev_speed = sim->state().ego.speed_mps;
  for (const Pose2& X : poses) {
    const WorldState& w = sim->StepWithEgo(X, 10.0);
    const auto p = libsumo::Vehicle::getPosition("ego");
    const Pose2 sumo = EgoPoseFromSumoFront(p.x, p.y, libsumo::Vehicle::getAngle("ego"));
    EXPECT_NEAR(sumo.x, X.x, 0.01);
    EXPECT_NEAR(sumo.y, X.y, 0.01);
    EXPECT_NEAR(WrapAngle(sumo.yaw - X.yaw), 0.0, 1e-3);
    EXPECT_DOUBLE_EQ(w.ego.X_WE.x, X.x);
    EXPECT_DOUBLE_EQ(w.ego.speed_mps, 10.0);
    EXPECT_NEAR(w.ego.accel_mps2, (10.0 - prev_speed) / 0.1, 1e-9);
    prev_speed = 10.0;
  }
  EXPECT_NEAR(sim->state().ego.yaw_rate_rps, (1.0 - 0.1) / 0.1, 1e-9);
  EXPECT_FALSE(sim->state().ego_arrived);
}

TEST(TrafficSim, HardBrakeEventMakesTheLeadDecelerate) {
  SimSetup s = LineSetup();
  SimEvent ev;
  ev.kind = SimEvent::Kind::kBrakeTo;
  ev.t_s = 1.0;
  ev.vehicle_id = "lead";  // resolved as the ego's leader at t = 1 s
  ev.speed_mps = 0.0;
  ev.decel_mps2 = 8.0;
  ev.duration_s = 3.0;
  s.events = {ev};
  auto sim = TrafficSim::Start(s);
  while (sim->state().t_s < 1.0 - 1e-9) sim->Step();
  const double v_at_event = FindAgent(sim->state(), "lead")->speed_mps;
  EXPECT_GT(v_at_event, 8.0);
  for (int i = 0; i < 5; ++i) sim->Step();  // 0.5 s at 8 m/s^2
  const AgentState* lead = FindAgent(sim->state(), "lead");
  ASSERT_NE(lead, nullptr);
  EXPECT_NEAR(lead->speed_mps, v_at_event - 4.0, 0.05);
  EXPECT_NEAR(lead->accel_mps2, -8.0, 0.05);
  for (int i = 0; i < 15; ++i) sim->Step();
  EXPECT_NEAR(FindAgent(sim->state(), "lead")->speed_mps, 0.0, 1e-9);  // held stopped
  EXPECT_TRUE(sim->sim_warnings().empty());
}

TEST(TrafficSim, StaticMapEgoStartIsDrivableAndFarOffRoadIsNot) {
  auto sim = TrafficSim::Start(LineSetup());
  const StaticMap& map = sim->static_map();
  const Pose2 X = sim->state().ego.X_WE;
  EXPECT_TRUE(map.IsDrivable(X.translation()));
  EXPECT_TRUE(map.IsDrivable(Vec2(X.x, -1.6)));           // the other lane of the same edge
  EXPECT_FALSE(map.IsDrivable(Vec2(X.x, X.y - 30.0)));    // 30 m off the road
  EXPECT_FALSE(map.IsDrivable(Vec2(X.x, X.y + 30.0)));
  // Route: lane 0 of A0B0, through junction B0, lane 0 of B0C0: ~400 m along y = -4.8.
  const Polyline2& route = map.route_W();
  ASSERT_FALSE(route.empty());
  EXPECT_NEAR(route.length_m(), 400.0, 1.0);
  EXPECT_NEAR(route.PointAt(300.0).y(), -4.8, 1e-6);
  bool has_junction = false;
  for (const auto& a : map.areas()) has_junction |= a.kind == MapAreaKind::kJunction;
  EXPECT_TRUE(has_junction);
}

TEST(TrafficSim, SequentialStartsInOneProcessAreDeterministic) {
  std::vector<double> xs[2];
  for (int run = 0; run < 2; ++run) {
    auto sim = TrafficSim::Start(LineSetup());
    for (int i = 0; i < 30; ++i) xs[run].push_back(sim->Step().agents.at(0).box_W.center.x());
  }
  EXPECT_EQ(xs[0], xs[1]);
}

TEST(TrafficSim, SecondLiveSimulationIsRefused) {
  auto sim = TrafficSim::Start(LineSetup());
  EXPECT_THROW(TrafficSim::Start(LineSetup()), SimError);
  sim->Step();
}

TEST(TrafficSim, BadNetGivesSimErrorNamingScenarioAndSumoMessage) {
  const std::string bad = SimTestDir() + "/bad.net.xml";
  std::ofstream(bad) << "<net>\n";
  SimSetup s = LineSetup();
  s.net_file = bad;
  try {
    TrafficSim::Start(s);
    FAIL() << "no SimError";
  } catch (const SimError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("tests/sim/line_scenario.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("bad.net.xml"), std::string::npos) << m;
  }
  // A good simulation starts afterwards.
  auto sim = TrafficSim::Start(LineSetup());
  sim->Step();
}

TEST(TrafficSim, MissingNetUnknownEdgeAndDisconnectedRouteAreSimErrors) {
  SimSetup s = LineSetup();
  s.net_file = SimTestDir() + "/no_such.net.xml";
  try {
    TrafficSim::Start(s);
    FAIL();
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such.net.xml"), std::string::npos) << e.what();
  }
  s = LineSetup();
  s.ego.route_edges = {"A0B0", "nope"};
  try {
    TrafficSim::Start(s);
    FAIL();
  } catch (const SimError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("line_scenario.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("'nope'"), std::string::npos) << m;
  }
  s = LineSetup();
  s.ego.route_edges = {"A0B0", "C0B0"};  // C0B0 does not follow A0B0
  try {
    TrafficSim::Start(s);
    FAIL();
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("no connection from edge 'A0B0' to edge 'C0B0'"), std::string::npos) << e.what();
  }
  auto sim = TrafficSim::Start(LineSetup());
  EXPECT_EQ(sim->state().ego_lane_id, "A0B0_0");
}

TEST(TrafficSim, EgoArrivesAtRouteEndAndEpisodeFinishes) {
  SimSetup s = LineSetup();
  s.ego.route_edges = {"A0B0"};
  s.ego.depart_pos_m = 150.0;
  s.duration_s = 30.0;
  auto sim = TrafficSim::Start(s);
  int steps = 0;
  while (!sim->Finished() && steps < 300) { sim->Step(); ++steps; }
  EXPECT_TRUE(sim->state().ego_arrived);
  EXPECT_LT(steps, 100);  // 50 m at ~10-14 m/s
}

TEST(TrafficSim, BlockingPropStopsTrafficBehindIt) {
  SimSetup s = LineSetup();
  s.route_files.clear();
  PropSetup p;
  p.id = "barrier0";
  p.cls = Occ3dClass::kBarrier;
  p.lane_id = "A0B0_0";
  p.lane_pos_m = 80.0;
  p.box_W.length = 1.0;
  p.box_W.width = 3.0;
  p.box_W.height = 1.0;
  s.props = {p};
  auto sim = TrafficSim::Start(s);
  EXPECT_TRUE(sim->sim_warnings().empty());  // the blocker vehicle was inserted
  ASSERT_EQ(sim->static_map().props().size(), 1u);
  const Box& b = sim->static_map().props()[0].box_W;
  EXPECT_NEAR(b.center.x(), 80.0, 1e-6);
  EXPECT_NEAR(b.center.y(), -4.8, 1e-6);
  EXPECT_NEAR(b.center.z(), 0.5, 1e-9);
  for (const auto& a : sim->state().agents) EXPECT_NE(a.id.find("prop"), 0u) << a.id;
  // The expert either changes to lane 1 or stops behind the barrier: never passes through lane 0.
  for (int i = 0; i < 150; ++i) {
    const WorldState& w = sim->Step();
    if (w.ego_lane_id == "A0B0_0") {
      EXPECT_LT(w.ego.box_W.center.x() + kEgoLength_m / 2, 79.5) << "t=" << w.t_s;
    }
  }
}

}  // namespace
}  // namespace occloop
