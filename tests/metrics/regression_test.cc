// `occloop check` decisions: each exit code on small summaries written here.
#include "metrics/regression.h"

#include <gtest/gtest.h>

#include <fstream>

#include "metrics/aggregate.h"

namespace occloop {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/regression_" + name;
  std::ofstream(path) << text;
  return path;
}

std::string Summary(double mean, double lo, double hi, int failed = 0, double completion = 0.9) {
  nlohmann::json j = {
      {"runs_failed", failed},
      {"metrics",
       {{"collision_rate", {{"mean", mean}, {"ci_low", lo}, {"ci_high", hi}, {"n", 12}, {"higher_is_better", false}}},
        {"route_completion",
         {{"mean", completion}, {"ci_low", completion - 0.05}, {"ci_high", completion + 0.05}, {"n", 12},
          {"higher_is_better", true}}}}}};
  return j.dump();
}

RegressionCheckResult Check(const std::string& base, const std::string& cand, double tol = 0.02,
                            std::vector<std::string> metrics = {"collision_rate"}) {
  RegressionCheckOptions o;
  o.baseline_path = base;
  o.candidate_path = cand;
  o.tolerance = tol;
  o.metrics = std::move(metrics);
  return CheckRegression(o);
}

TEST(RegressionTest, SameSummaryPasses) {
  const std::string b = Write("same.json", Summary(0.0, 0.0, 0.0));
  const RegressionCheckResult r = Check(b, b);
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].verdict, "ok");
}

TEST(RegressionTest, CollidingMoreBeyondNoiseFails) {
  const std::string b = Write("base0.json", Summary(0.0, 0.0, 0.0));
  const std::string c = Write("cand_bad.json", Summary(0.25, 0.0833, 0.5));
  const RegressionCheckResult r = Check(b, c);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.rows[0].verdict, "REGRESSED");
  RegressionCheckOptions o;
  o.baseline_path = b;
  o.candidate_path = c;
  const std::string table = FormatRegressionTable(o, r);
  EXPECT_NE(table.find("collision_rate"), std::string::npos);
  EXPECT_NE(table.find("REGRESSION"), std::string::npos);
}

TEST(RegressionTest, WorseWithinNoiseOrToleranceStillPasses) {
  const std::string b = Write("base1.json", Summary(0.0, 0.0, 0.0));
  // One collision in 12 runs: the candidate's interval reaches the baseline's.
  const RegressionCheckResult noise = Check(b, Write("cand_noise.json", Summary(0.0833, 0.0, 0.25)));
  EXPECT_EQ(noise.exit_code, 0);
  EXPECT_EQ(noise.rows[0].verdict, "worse (within noise)");
  // Clearly separated intervals, but within the tolerance.
  const RegressionCheckResult tol = Check(b, Write("cand_tol.json", Summary(0.015, 0.01, 0.02)));
  EXPECT_EQ(tol.exit_code, 0);
  EXPECT_EQ(tol.rows[0].verdict, "worse (within tolerance)");
  // Overlapping intervals, but the candidate's whole interval is beyond baseline mean + tolerance.
  const std::string b2 = Write("base2.json", Summary(0.1, 0.0, 0.3));
  EXPECT_EQ(Check(b2, Write("cand_beyond.json", Summary(0.3, 0.2, 0.45))).exit_code, 1);
  EXPECT_EQ(Check(b2, Write("cand_overlap.json", Summary(0.3, 0.1, 0.45))).exit_code, 0);
}

TEST(RegressionTest, HigherIsBetterMetricsAreMirrored) {
  const std::string b = Write("base_rc.json", Summary(0.0, 0.0, 0.0, 0, 0.9));
  EXPECT_EQ(Check(b, Write("cand_rc_bad.json", Summary(0.0, 0.0, 0.0, 0, 0.6)), 0.02, {"route_completion"}).exit_code, 1);
  EXPECT_EQ(Check(b, Write("cand_rc_good.json", Summary(0.0, 0.0, 0.0, 0, 1.0)), 0.02, {"route_completion"}).exit_code, 0);
}

TEST(RegressionTest, MoreFailedRunsFail) {
  const std::string b = Write("base_f.json", Summary(0.0, 0.0, 0.0, 0));
  const RegressionCheckResult r = Check(b, Write("cand_f.json", Summary(0.0, 0.0, 0.0, 2)));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(r.failed_runs_regressed);
}

TEST(RegressionTest, BadInputIsExitTwoWithOneLineNamingFileAndKey) {
  const std::string b = Write("base_ok.json", Summary(0.0, 0.0, 0.0));
  const std::string missing = ::testing::TempDir() + "/regression_does_not_exist.json";
  RegressionCheckResult r = Check(b, missing);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.error.find(missing), std::string::npos) << r.error;

  const std::string malformed = Write("malformed.json", "{\"metrics\": {");
  r = Check(malformed, b);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.error.find(malformed), std::string::npos) << r.error;

  r = Check(b, b, 0.02, {"driving_score"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.error, b + ": metrics.driving_score: missing metric (this summary has: collision_rate, route_completion)");
  EXPECT_EQ(r.error.find('\n'), std::string::npos);

  const std::string no_mean = Write("no_mean.json", R"({"runs_failed": 0, "metrics": {"collision_rate": {"ci_low": 0, "ci_high": 0}}})");
  r = Check(b, no_mean);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.error, no_mean + ": metrics.collision_rate.mean: missing key");
}

TEST(RegressionTest, EndToEndFromSuiteSummaries) {
  auto runs = [](int colliding) {
    std::vector<RunRecord> out;
    for (int i = 0; i < 12; ++i) {
      RunRecord r;
      r.run_id = "s-s" + std::to_string(i);
      r.scenario = "s";
      r.scenario_type = "t";
      r.seed = i;
      r.ok = true;
      r.metrics = {{"at_fault_collisions", i < colliding ? 1 : 0}, {"distance_driven_m", 100.0}};
      out.push_back(r);
    }
    return out;
  };
  const std::string b = Write("suite_base.json", BuildSuiteSummary(runs(0)).dump(2));
  EXPECT_EQ(Check(b, Write("suite_same.json", BuildSuiteSummary(runs(0)).dump(2))).exit_code, 0);
  EXPECT_EQ(Check(b, Write("suite_bad.json", BuildSuiteSummary(runs(6)).dump(2))).exit_code, 1);
}

}  // namespace
}  // namespace occloop
