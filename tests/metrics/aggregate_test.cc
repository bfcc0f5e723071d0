// Suite aggregation: means, bootstrap intervals, pooled ratios, failed runs.
#include "metrics/aggregate.h"

#include <gtest/gtest.h>

#include <cmath>

namespace occloop {
namespace {

RunRecord MakeRun(const std::string& id, const std::string& type, int at_fault, double distance_m, double completion,
              bool ok = true) {
  RunRecord r;
  r.run_id = id;
  r.scenario = id.substr(0, id.find("-s"));
  r.scenario_type = type;
  r.seed = 1;
  r.ok = ok;
  if (!ok) {
    r.error = "SUMO: unknown edge 'e9', in scenarios/x.yaml";
    return r;
  }
  r.metrics = {{"at_fault_collisions", at_fault},
               {"distance_driven_m", distance_m},
               {"route_completion", completion},
               {"offroad", false},
               {"comfortable", true},
               {"min_ttc_s", nullptr},
               {"ade_m", nullptr},
               {"decisions", 10},
               {"gate_rejections", at_fault},
               {"fallback_successes", 0},
               {"driving_score", completion}};
  return r;
}

TEST(AggregateTest, ConstantValuesHaveAPointInterval) {
  const Estimate e = BootstrapMean({0.5, 0.5, 0.5}, {}, 7);
  EXPECT_EQ(e.n, 3);
  EXPECT_DOUBLE_EQ(e.mean, 0.5);
  EXPECT_DOUBLE_EQ(e.ci_low, 0.5);
  EXPECT_DOUBLE_EQ(e.ci_high, 0.5);
  const Estimate none = BootstrapMean({std::nan("")}, {}, 7);
  EXPECT_EQ(none.n, 0);
  EXPECT_TRUE(std::isnan(none.mean));
}

TEST(AggregateTest, BootstrapIntervalIsSeededAndBracketsTheMean) {
  const std::vector<double> v = {0, 0, 0, 1, 0, 1, 0, 0};
  const Estimate a = BootstrapMean(v, {}, 42), b = BootstrapMean(v, {}, 42);
  EXPECT_DOUBLE_EQ(a.mean, 0.25);
  EXPECT_EQ(a.ci_low, b.ci_low);
  EXPECT_EQ(a.ci_high, b.ci_high);
  EXPECT_LT(a.ci_low, 0.25);
  EXPECT_GT(a.ci_high, 0.25);
  EXPECT_GE(a.ci_low, 0.0);
  EXPECT_LE(a.ci_high, 1.0);
  // A resample mean is a multiple of 1/8: the 2.5 % / 97.5 % quantiles of 2000
  // resamples of Binomial(8, 0.25)/8 are 0 and 0.625 (P(X >= 6) ~ 0.4 %, P(X >= 5) ~ 2.7 %).
  EXPECT_DOUBLE_EQ(a.ci_low, 0.0);
  EXPECT_NEAR(a.ci_high, 0.5625, 0.0625 + 1e-12);
}

TEST(AggregateTest, SummaryMeansPooledRatesAndFailedRuns) {
  const std::vector<RunRecord> runs = {
      MakeRun("follow-s1", "car_following", 1, 500.0, 1.0),
      MakeRun("follow-s2", "car_following", 0, 1500.0, 0.5),
      MakeRun("left-s1", "unprotected_left", 2, 0.0, 0.0),
      MakeRun("left-s2", "unprotected_left", 0, 0.0, 0.0, /*ok=*/false),
  };
  const nlohmann::json s = BuildSuiteSummary(runs);
  EXPECT_EQ(s["runs_total"], 4);
  EXPECT_EQ(s["runs_ok"], 3);
  EXPECT_EQ(s["runs_failed"], 1);
  ASSERT_EQ(s["failed"].size(), 1u);
  EXPECT_EQ(s["failed"][0]["run_id"], "left-s2");
  EXPECT_EQ(s["failed"][0]["error"], "SUMO: unknown edge 'e9', in scenarios/x.yaml");
  const auto& m = s["metrics"];
  // 2 of 3 finished runs had an at-fault collision.
  EXPECT_NEAR(m["collision_rate"]["mean"].get<double>(), 0.666667, 1e-12);
  EXPECT_EQ(m["collision_rate"]["n"], 3);
  EXPECT_FALSE(m["collision_rate"]["higher_is_better"].get<bool>());
  // Pooled: 3 collisions over 2 km = 150 per 100 km (not a mean of per-run rates).
  EXPECT_DOUBLE_EQ(m["at_fault_collisions_per_100km"]["mean"].get<double>(), 150.0);
  EXPECT_DOUBLE_EQ(m["route_completion"]["mean"].get<double>(), 0.5);
  EXPECT_TRUE(m["route_completion"]["higher_is_better"].get<bool>());
  // Pooled gate rejections: 3 of 30 decisions.
  EXPECT_DOUBLE_EQ(m["gate_rejection_rate"]["mean"].get<double>(), 0.1);
  // min TTC never finite: no TTC violation; ADE null in every run: no estimate.
  EXPECT_DOUBLE_EQ(m["ttc_violation_rate"]["mean"].get<double>(), 0.0);
  EXPECT_EQ(m["ade_m"]["n"], 0);
  EXPECT_TRUE(m["ade_m"]["mean"].is_null());
  // Breakdown by type.
  EXPECT_DOUBLE_EQ(s["by_type"]["car_following"]["metrics"]["collision_rate"]["mean"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(s["by_type"]["unprotected_left"]["metrics"]["collision_rate"]["mean"].get<double>(), 1.0);
  EXPECT_EQ(s["by_type"]["unprotected_left"]["runs_failed"], 1);
  EXPECT_TRUE(s["by_type"]["unprotected_left"]["metrics"]["at_fault_collisions_per_100km"]["mean"].is_null());
  // Per-run rows in input order.
  ASSERT_EQ(s["runs"].size(), 4u);
  EXPECT_EQ(s["runs"][3]["status"], "failed");
  EXPECT_EQ(s["runs"][0]["values"]["collision_rate"], 1.0);
  // Same input, same bytes.
  EXPECT_EQ(s.dump(2), BuildSuiteSummary(runs).dump(2));
  const std::string table = SuiteSummaryTable(s);
  EXPECT_NE(table.find("FAILED left-s2"), std::string::npos);
  EXPECT_NE(table.find("collision_rate"), std::string::npos);
}

TEST(AggregateTest, ComparisonTablePutsTheReferenceBesideTheRun) {
  nlohmann::json run = BuildSuiteSummary({MakeRun("follow-s1", "car_following", 0, 500.0, 0.5),
                                          MakeRun("follow-s2", "car_following", 0, 300.0, 0.25)});
  run["planner"] = "preworld";
  nlohmann::json expert = BuildSuiteSummary({MakeRun("follow-s1", "car_following", 0, 900.0, 1.0)});
  expert["planner"] = "expert";
  const std::string table = SuiteComparisonTable(run, expert);
  EXPECT_NE(table.find("this run: preworld (2 runs)"), std::string::npos) << table;
  EXPECT_NE(table.find("reference: expert (1 runs)"), std::string::npos) << table;
  // route_completion: 0.375 here, 1.0 for the reference, delta -0.625.
  const size_t row = table.find("route_completion (+)");
  ASSERT_NE(row, std::string::npos) << table;
  const std::string line = table.substr(row, table.find('\n', row) - row);
  EXPECT_NE(line.find("0.3750"), std::string::npos) << line;
  EXPECT_NE(line.find("1.0000"), std::string::npos) << line;
  EXPECT_NE(line.find("-0.6250"), std::string::npos) << line;
  // A metric neither summary measured (no model: no occupancy score) is left out.
  EXPECT_EQ(table.find("occupancy_miou"), std::string::npos) << table;
}

TEST(AggregateTest, CsvOneRowPerRun) {
  const std::vector<RunRecord> runs = {MakeRun("follow-s1", "car_following", 1, 500.0, 1.0),
                                       MakeRun("left-s2", "unprotected_left", 0, 0.0, 0.0, false)};
  const std::string csv = SuiteSummaryCsv(runs);
  std::vector<std::string> lines;
  size_t start = 0;
  for (size_t p; (p = csv.find('\n', start)) != std::string::npos; start = p + 1) lines.push_back(csv.substr(start, p - start));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].rfind("run_id,scenario,scenario_type,seed,status,error,at_fault_collisions,", 0), 0u);
  EXPECT_EQ(lines[1].rfind("follow-s1,follow,car_following,1,ok,,1,,500,", 0), 0u) << lines[1];
  // The error holds a comma: quoted.
  EXPECT_NE(lines[2].find("failed,\"SUMO: unknown edge 'e9', in scenarios/x.yaml\""), std::string::npos) << lines[2];
}

}  // namespace
}  // namespace occloop
