#include "scenarios/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "sim/traffic_sim.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using testing::BinaryDir;
using testing::SourceDir;

std::string Cache() { return BinaryDir() + "/scenario_test_cache"; }

std::string WriteScenario(const std::string& name, const std::string& text) {
  const std::string dir = BinaryDir() + "/scenario_test_files";
  fs::create_directories(dir);
  const std::string f = dir + "/" + name;
  std::ofstream(f) << text;
  return f;
}

const char* kGood = R"(name: t
type: car_following
duration_s: 5
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 100, lanes: 1}
ego: {route: [A0B0, B0C0], depart_pos_m: 5, depart_speed_mps: 5}
)";

std::string ErrorOf(const std::string& file) {
  try {
    LoadScenario(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioValidation, UnknownKeyNamesFileAndKey) {
  const std::string f = WriteScenario("unknown_key.yaml", std::string(kGood) + "colour: red\n");
  const std::string m = ErrorOf(f);
  EXPECT_NE(m.find("unknown_key.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("colour"), std::string::npos) << m;
}

TEST(ScenarioValidation, WrongTypeNamesKeyPathAndExpectedType) {
  std::string text = kGood;
  text.replace(text.find("duration_s: 5"), 13, "duration_s: long");
  const std::string m = ErrorOf(WriteScenario("wrong_type.yaml", text));
  EXPECT_NE(m.find("wrong_type.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("duration_s"), std::string::npos) << m;
  EXPECT_NE(m.find("number"), std::string::npos) << m;
}

TEST(ScenarioValidation, NestedBadValuesNameTheirPath) {
  std::string text = kGood;
  text.replace(text.find("kind: grid"), 10, "kind: hexagon");
  std::string m = ErrorOf(WriteScenario("bad_kind.yaml", text));
  EXPECT_NE(m.find("network.generate.kind"), std::string::npos) << m;
  EXPECT_NE(m.find("hexagon"), std::string::npos) << m;
  m = ErrorOf(WriteScenario("bad_event.yaml", std::string(kGood) + "events:\n  - {t_s: 1, kind: teleport}\n"));
  EXPECT_NE(m.find("bad_event.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("kind"), std::string::npos) << m;
  EXPECT_NE(m.find("teleport"), std::string::npos) << m;
  m = ErrorOf(WriteScenario("no_ego.yaml", "name: x\ntype: y\nnetwork: {file: nowhere.net.xml}\n"));
  EXPECT_NE(m.find("network.file"), std::string::npos) << m;
  EXPECT_NE(m.find("nowhere.net.xml"), std::string::npos) << m;
}

TEST(ScenarioValidation, SuiteWithBadScenarioFailsAndRunIdsAreNamed) {
  const std::string good = WriteScenario("good.yaml", kGood);
  const std::string suite = WriteScenario("suite.yaml", "name: s\nscenarios:\n  - {file: good.yaml, seeds: [3, 1]}\n");
  const Suite s = LoadSuite(suite);
  ASSERT_EQ(s.entries.size(), 2u);
  EXPECT_EQ(s.entries[0].run_id(), "t-s1");
  EXPECT_EQ(s.entries[1].run_id(), "t-s3");
  EXPECT_EQ(s.entries[0].scenario_type, "car_following");
  WriteScenario("bad.yaml", std::string(kGood) + "colour: red\n");
  const std::string bad = WriteScenario("bad_suite.yaml", "scenarios:\n  - {file: good.yaml}\n  - {file: bad.yaml}\n");
  try {
    LoadSuite(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("colour"), std::string::npos) << e.what();
  }
}

TEST(Suites, DefaultSuiteHasTwelveDistinctValidScenarios) {
  const Suite s = LoadSuite(SourceDir() + "/scenarios/suites/default.yaml");
  EXPECT_GE(s.entries.size(), 12u);
  std::set<std::string> types, names;
  for (const auto& e : s.entries) {
    types.insert(e.scenario_type);
    names.insert(e.scenario_name);
    const ScenarioSpec spec = LoadScenario(e.scenario_file);
    EXPECT_GE(spec.duration_s, 20.0) << e.scenario_file;
    EXPECT_LE(spec.duration_s, 40.0) << e.scenario_file;
  }
  EXPECT_GE(names.size(), 12u);
  EXPECT_GE(types.size(), 11u);  // two scenarios may share a tag, not more
}

TEST(Materialise, GenerationIsCachedAndDeterministic) {
  const ScenarioSpec spec = LoadScenario(SourceDir() + "/scenarios/smoke/signalised_crossing.yaml");
  const std::string cache = Cache() + "/det";
  fs::remove_all(cache);
  const SimSetup a = MaterialiseScenario(spec, 4, cache);
  const SimSetup b = MaterialiseScenario(spec, 4, cache);
  EXPECT_EQ(a.net_file, b.net_file);
  EXPECT_EQ(a.route_files, b.route_files);
  ASSERT_EQ(a.route_files.size(), 2u);
  auto read = [](const std::string& f) { std::ifstream in(f); std::stringstream ss; ss << in.rdbuf(); return ss.str(); };
  const std::string routes_a = read(a.route_files[0]);
  const std::string net_a = read(a.net_file);
  // SUMO's header comment (date, temporary paths) is stripped.
  EXPECT_EQ(routes_a.find("generated on"), std::string::npos);
  EXPECT_EQ(net_a.find("generated on"), std::string::npos);
  EXPECT_EQ(routes_a.find(".tmp."), std::string::npos);
  EXPECT_NE(routes_a.find("<routes"), std::string::npos);
  fs::remove_all(cache);  // regenerate from scratch: the very same bytes
  const SimSetup c = MaterialiseScenario(spec, 4, cache);
  EXPECT_EQ(routes_a, read(c.route_files[0]));
  EXPECT_EQ(net_a, read(c.net_file));
  EXPECT_EQ(a.ego.route_edges, (std::vector<std::string>{"left0A0", "A0B0", "B0right0"}));
  EXPECT_EQ(a.seed, 4u);
}

TEST(Materialise, EgoFromToIsRoutedAndBadEdgeIsSimError) {
  const std::string f = WriteScenario("fromto.yaml", R"(name: ft
type: x
duration_s: 5
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 100, lanes: 1}
ego: {from: A0B0, to: B0C0}
)");
  const SimSetup s = MaterialiseScenario(LoadScenario(f), 0, Cache());
  EXPECT_EQ(s.ego.route_edges, (std::vector<std::string>{"A0B0", "B0C0"}));
  const std::string g = WriteScenario("fromto_bad.yaml", R"(name: ftb
type: x
duration_s: 5
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 100, lanes: 1}
ego: {from: A0B0, to: nowhere}
)");
  try {
    MaterialiseScenario(LoadScenario(g), 0, Cache());
    FAIL();
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("fromto_bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
  }
  // An unknown route edge reaches TrafficSim::Start as a SimError naming the scenario.
  const std::string h = WriteScenario("unknown_edge.yaml", R"(name: ue
type: x
duration_s: 5
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 100, lanes: 1}
ego: {route: [A0B0, Z9Z9]}
)");
  try {
    TrafficSim::Start(MaterialiseScenario(LoadScenario(h), 0, Cache()));
    FAIL();
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown_edge.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Z9Z9"), std::string::npos) << e.what();
  }
}

TEST(SmokeSuite, ExpertCompletesEveryScenarioWithTrafficAndNoSumoWarnings) {
  const Suite s = LoadSuite(SourceDir() + "/scenarios/suites/smoke.yaml");
  ASSERT_EQ(s.entries.size(), 3u);
  for (const auto& e : s.entries) {
    const SimSetup setup = MaterialiseScenario(LoadScenario(e.scenario_file), e.seed, Cache());
    EXPECT_LE(setup.duration_s, 12.0);
    auto sim = TrafficSim::Start(setup);
    int steps_with_traffic = 0;
    while (!sim->Finished()) steps_with_traffic += !sim->Step().agents.empty();
    EXPECT_NEAR(sim->state().t_s, setup.duration_s, 1e-9) << e.run_id();
    EXPECT_GT(steps_with_traffic, 0) << e.run_id();
    EXPECT_TRUE(sim->sim_warnings().empty()) << e.run_id() << ": " << sim->sim_warnings().front();
  }
}

// The hard-braking smoke scenario: a constant-velocity ego runs into the
// stopped lead (box overlap), SUMO's expert does not.
TEST(SmokeSuite, HardBrakingLeadHitsConstantVelocityEgoButNotTheExpert) {
  const ScenarioSpec spec = LoadScenario(SourceDir() + "/scenarios/smoke/hard_braking_lead.yaml");
  SimSetup setup = MaterialiseScenario(spec, 0, Cache());
  auto min_gap = [](const WorldState& w) {
    double g = 1e9;
    for (const auto& a : w.agents) {
      if (std::abs(a.box_W.center.y() - w.ego.box_W.center.y()) > 1.0) continue;  // same lane
      const double dx = a.box_W.center.x() - w.ego.box_W.center.x();
      if (dx > 0) g = std::min(g, dx - 0.5 * (a.box_W.length + w.ego.box_W.length));
    }
    return g;
  };
  double expert_gap = 1e9;
  {
    auto sim = TrafficSim::Start(setup);
    while (!sim->Finished()) expert_gap = std::min(expert_gap, min_gap(sim->Step()));
  }
  EXPECT_GT(expert_gap, 0.5);
  setup.expert_drives_ego = false;
  double cv_gap = 1e9;
  {
    auto sim = TrafficSim::Start(setup);
    Pose2 X = sim->state().ego.X_WE;
    const double v = sim->state().ego.speed_mps;
    while (!sim->Finished()) {
      X.x += v * std::cos(X.yaw) * 0.1;
      X.y += v * std::sin(X.yaw) * 0.1;
      cv_gap = std::min(cv_gap, min_gap(sim->StepWithEgo(X, v)));
    }
  }
  EXPECT_LT(cv_gap, 0.0);  // boxes overlap: a collision
}

}  // namespace
}  // namespace occloop
