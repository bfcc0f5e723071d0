// Runner pieces that need no simulator: shards, result files, run.yaml,
// summaries and progress text.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/io.h"
#include "metrics/closed_loop.h"
#include "metrics/metric_catalog.h"
#include "runner/batch.h"
#include "runner/decision_sensors.h"
#include "runner/model_planner.h"
#include "runner/video.h"
#include "runner/progress.h"
#include "runner/results.h"
#include "runner/summary.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string dir = testing::BinaryDir() + "/runner_unit_test/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

RunIdentity Id(int index, const std::string& scenario, const std::string& type, uint64_t seed) {
  RunIdentity id;
  id.index = index;
  id.scenario = scenario;
  id.scenario_type = type;
  id.seed = seed;
  id.run_id = scenario + "-s" + std::to_string(seed);
  id.scenario_file = "/somewhere/scenarios/" + scenario + ".yaml";
  id.planner = "constant-velocity";
  return id;
}

EpisodeResult Ok(int index, const std::string& scenario, const std::string& type, int at_fault, double progress_ratio,
                 double distance_m) {
  EpisodeResult r;
  r.id = Id(index, scenario, type, 1);
  r.ok = true;
  r.metrics = {{"at_fault_collisions", at_fault},
               {"progress_ratio", progress_ratio},
               {"distance_driven_m", distance_m},
               {"duration_s", 10.0},
               {"offroad", false},
               {"comfortable", true},
               {"ade_m", nullptr}};
  return r;
}

// The model's planners drive PlannerInput::proposal; without one (the model
// failed) the waypoints are NaN, which a gate rejects as "nan".
TEST(RunnerModelPlannerTest, DrivesTheProposalOrNaN) {
  const StaticMap map({}, {}, Polyline2({{0, 0}, {100, 0}}));
  PlannerInput in;
  in.map = &map;
  Trajectory proposal;
  for (int k = 0; k < kHorizonWaypoints; ++k) proposal.p_E[k] = Vec2(5.0 * (k + 1), 0.1 * k);
  in.proposal = &proposal;
  std::unique_ptr<Planner> bare = MakeRunnerPlanner("model");
  EXPECT_EQ(bare->Plan(in).trajectory.p_E[5], proposal.p_E[5]);
  EXPECT_FALSE(bare->Plan(in).gate.has_value());
  in.proposal = nullptr;
  EXPECT_FALSE(bare->Plan(in).trajectory.AllFinite());
  std::unique_ptr<Planner> gated = MakeRunnerPlanner("model+gate");
  EXPECT_EQ(gated->name(), "model+gate");
  const PlanResult r = gated->Plan(in);
  ASSERT_TRUE(r.gate.has_value());
  EXPECT_FALSE(r.gate->accepted);
  EXPECT_EQ(r.gate->reason, "nan");
  EXPECT_THROW(MakeRunnerPlanner("nobody"), std::invalid_argument);
}

// Each --perception name has its Perception, chosen once per episode.
TEST(RunnerPerceptionTest, OnePerceptionPerName) {
  const StaticMap map({}, {}, Polyline2({{0, 0}, {100, 0}}));
  WorldState w;
  w.t_s = 2.5;
  AgentState a;
  a.id = "car0";
  w.agents.push_back(a);
  EXPECT_EQ(MakeLoopPerception("oracle", nullptr, nullptr)->Perceive(w, map).agents.size(), 1u);
  std::optional<OccupancyForecast> latest;
  std::unique_ptr<Perception> model = MakeLoopPerception("model", nullptr, &latest);
  EXPECT_EQ(model->name(), "model");
  Perceived p = model->Perceive(w, map);
  EXPECT_FALSE(p.occupancy.has_value()) << "no prediction yet";
  EXPECT_TRUE(p.agents.empty());
  EXPECT_EQ(p.t_s, 2.5);
  latest = OccupancyForecast{};
  latest->grids.resize(4);
  p = model->Perceive(w, map);
  ASSERT_TRUE(p.occupancy.has_value());
  EXPECT_EQ(p.occupancy->grids.size(), 4u);
  EXPECT_THROW(MakeLoopPerception("oracle-occupancy", nullptr, nullptr), std::invalid_argument);
  EXPECT_THROW(MakeLoopPerception("model", nullptr, nullptr), std::invalid_argument);
  EXPECT_THROW(MakeLoopPerception("lidar", nullptr, nullptr), std::invalid_argument);
}

// The video's status text is word-wrapped to the column's width.
TEST(RunnerVideoTest, WrapTextFitsTheWidth) {
  const std::vector<std::string> lines = WrapText("emergency_stop (collision)", 0.45, 140);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "emergency_stop");
  EXPECT_EQ(lines[1], "(collision)");
  EXPECT_EQ(WrapText("fallback", 0.45, 140), std::vector<std::string>{"fallback"});
  // A word wider than the column is cut, never dropped.
  std::string joined;
  for (const std::string& l : WrapText("abcdefghijklmnopqrstuvwxyz", 0.45, 60)) joined += l;
  EXPECT_EQ(joined, "abcdefghijklmnopqrstuvwxyz");
  EXPECT_TRUE(WrapText("", 0.45, 60).empty());
}

TEST(RunnerShardTest, ParsesAndSelectsByModulo) {
  const Shard s = Shard::Parse("1/3");
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.count, 3);
  std::vector<size_t> picked;
  for (size_t i = 0; i < 8; ++i)
    if (s.Contains(i)) picked.push_back(i);
  EXPECT_EQ(picked, (std::vector<size_t>{1, 4, 7}));
  EXPECT_EQ(s.ToString(), "1/3");
  EXPECT_TRUE(Shard::Parse("0/1").Contains(5));
}

TEST(RunnerShardTest, RejectsMalformedText) {
  for (const char* bad : {"3/3", "1", "/2", "1/", "a/2", "-1/2", "1/0", "1/2/3"}) {
    try {
      Shard::Parse(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("\"") + bad + "\""), std::string::npos) << e.what();
    }
  }
}

TEST(RunnerResultsTest, OneLineCollapsesWhitespace) {
  EXPECT_EQ(OneLine("  a\nb \t c\r\n\n"), "a b c");
  EXPECT_EQ(OneLine(""), "");
  EXPECT_EQ(FailedResult(Id(0, "x", "t", 1), "\n").error, "unknown error");
}

TEST(RunnerResultsTest, ResultRoundTripsAndStoresOnlyTheFileName) {
  const std::string dir = FreshDir("roundtrip");
  EpisodeResult r = Ok(2, "cut_in", "cut_in", 1, 0.5, 120.0);
  r.sim_warnings = {"Teleporting vehicle 'v1'"};
  WriteResult(dir, r);
  const nlohmann::json j = ReadJsonFile(ResultPath(dir));
  EXPECT_EQ(j.at("scenario_file"), "cut_in.yaml");
  EXPECT_EQ(j.at("status"), "ok");
  const std::optional<EpisodeResult> back = ReadResult(dir);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->ToJson(), r.ToJson());
  EXPECT_FALSE(ReadResult(dir + "/nothing-here").has_value());
}

TEST(RunnerResultsTest, MalformedResultNamesFileAndKey) {
  const std::string dir = FreshDir("malformed");
  WriteFileAtomic(ResultPath(dir), R"({"index": 0, "run_id": "a-s1"})");
  try {
    ReadResult(dir);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), ResultPath(dir));
    EXPECT_EQ(e.key(), "scenario");
  }
  WriteFileAtomic(ResultPath(dir), R"({"index": 0, "run_id": "a-s1", "scenario": "a", "scenario_type": "t",
    "scenario_file": "a.yaml", "seed": 1, "planner": "expert", "status": "maybe", "error": "", "metrics": null,
    "sim_warnings": []})");
  try {
    ReadResult(dir);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "status");
    EXPECT_NE(std::string(e.what()).find("maybe"), std::string::npos);
  }
}

TEST(RunnerResultsTest, RunConfigRoundTrips) {
  const std::string dir = FreshDir("run_yaml");
  RunConfig c;
  c.occloop_version = "0.1.0";
  c.suite_file = "scenarios/suites/smoke.yaml";
  c.suite_name = "smoke";
  c.suite_entries = 3;
  c.planner = "expert";
  c.jobs = 2;
  c.shard_index = 1;
  c.shard_count = 2;
  c.resume = true;
  c.cache_dir = "/tmp/cache";
  c.runs = {{1, "b-s7", "scenarios/b.yaml", 7}};
  WriteRunConfig(dir, c);
  const std::optional<RunConfig> back = ReadRunConfig(dir);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->suite_name, "smoke");
  EXPECT_EQ(back->suite_entries, 3);
  EXPECT_EQ(back->shard_index, 1);
  EXPECT_EQ(back->shard_count, 2);
  EXPECT_TRUE(back->resume);
  ASSERT_EQ(back->runs.size(), 1u);
  EXPECT_EQ(back->runs[0].run_id, "b-s7");
  EXPECT_EQ(back->runs[0].seed, 7u);
  EXPECT_TRUE(back->merged_from.empty());
}

TEST(RunnerSummaryTest, WrapsTheSuiteAggregateWithSuiteAndPlanner) {
  std::vector<EpisodeResult> results = {Ok(0, "a", "follow", 1, 0.5, 100.0), Ok(1, "b", "follow", 0, 1.0, 300.0),
                                        FailedResult(Id(2, "c", "cut_in", 1), "c.yaml: network: bad\nfile")};
  const nlohmann::json s = BuildSummary("smoke", "constant-velocity", results);
  EXPECT_EQ(s.at("suite"), "smoke");
  EXPECT_EQ(s.at("planner"), "constant-velocity");
  EXPECT_EQ(s.at("runs_total"), 3);
  EXPECT_EQ(s.at("runs_ok"), 2);
  EXPECT_EQ(s.at("runs_failed"), 1);
  // One of the two finished runs had an at-fault collision; the failed one is left out.
  EXPECT_DOUBLE_EQ(s.at("metrics").at("collision_rate").at("mean").get<double>(), 0.5);
  EXPECT_EQ(s.at("metrics").at("collision_rate").at("n"), 2);
  ASSERT_EQ(s.at("failed").size(), 1u);
  EXPECT_EQ(s.at("failed")[0].at("run_id"), "c-s1");
  EXPECT_EQ(s.at("failed")[0].at("error"), "c.yaml: network: bad file");
  ASSERT_EQ(s.at("runs").size(), 3u);  // suite order
  EXPECT_EQ(s.at("runs")[0].at("run_id"), "a-s1");
  EXPECT_EQ(s.at("runs")[2].at("status"), "failed");

  const std::string csv = SummaryCsv(results);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  EXPECT_NE(csv.find("\nc-s1,c,cut_in,1,failed,c.yaml: network: bad file,"), std::string::npos) << csv;
  const std::string table = SummaryTable(s);
  EXPECT_NE(table.find("runs: 2 ok, 1 failed"), std::string::npos) << table;
  EXPECT_NE(table.find("smoke / constant-velocity"), std::string::npos) << table;
  EXPECT_NE(table.find("c-s1: c.yaml: network: bad file"), std::string::npos) << table;
  // One line per run, with its at-fault collisions.
  EXPECT_NE(table.find("a-s1                               ok             1"), std::string::npos) << table;
}

TEST(RunnerProgressTest, FormatsBarAndEta) {
  EXPECT_EQ(FormatDuration(65), "1:05");
  EXPECT_EQ(FormatDuration(3723), "1:02:03");
  EXPECT_EQ(FormatDuration(-1), "--:--");
  ProgressState p;
  p.total = 4;
  p.done = 1;
  p.failed = 1;
  p.elapsed_s = 10;
  EXPECT_DOUBLE_EQ(EstimateRemaining_s(p), 30.0);
  EXPECT_EQ(ProgressBar(p, 8), "[##......] 1/4 runs, 1 failed, 0:10 elapsed, ETA 0:30");
  p.done = 0;
  EXPECT_EQ(EstimateRemaining_s(p), -1.0);
  p.done = 2;
  EXPECT_EQ(ProgressLine(p, "cut_in-s1", false, "boom", 3.26), "[2/4] cut_in-s1 failed (3.3 s): boom");
}

// Every key a model run's result.json "metrics" holds (ClosedLoopMetrics,
// the online occupancy scores, model_failures) is a declared per-run field,
// and every declared per-run field is written.
TEST(RunnerMetricCatalogTest, EveryKeyAResultWritesIsDeclared) {
  nlohmann::json metrics = ClosedLoopMetrics().ToJson();
  OccupancyScorer().AddToMetrics(&metrics);
  metrics[metric::kModelFailures.name] = 0;
  std::set<std::string> written, declared;
  for (const auto& [key, value] : metrics.items()) {
    written.insert(key);
    const MetricDecl* d = FindMetric(key.c_str());
    ASSERT_NE(d, nullptr) << key << " is written to result.json but not declared in metrics/metric_catalog.h";
    EXPECT_TRUE(d->per_run) << key;
  }
  for (const MetricDecl* d : metric::kCatalog) {
    if (d->per_run) declared.insert(d->name);
  }
  EXPECT_EQ(written, declared);
}

}  // namespace
}  // namespace occloop
