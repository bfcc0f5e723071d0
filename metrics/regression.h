// The regression check behind `occloop check` (docs/metrics.md, "Aggregation"):
// compares a candidate suite summary against a baseline with the bootstrap
// intervals BuildSuiteSummary wrote.
//
// Rule, per checked metric (tolerance t, absolute, in the metric's units),
// for a metric where higher is worse (collision_rate, ...):
//   regressed  <=>  cand.mean - base.mean > t
//              AND (cand.ci_low > base.ci_high          intervals disjoint
//                   OR cand.ci_low > base.mean + t)     all of the candidate's
//                                                        interval beyond tolerance
// and mirrored for a metric where higher is better (route_completion, ...):
//   regressed  <=>  base.mean - cand.mean > t
//              AND (cand.ci_high < base.ci_low OR cand.ci_high < base.mean - t).
// The direction comes from the metric's "higher_is_better" in the summary.
// Besides the metrics, a candidate with more failed runs than the baseline
// regresses (a crashing planner must not pass by colliding less), unless
// allow_failed_runs is set.
#pragma once

#include <string>
#include <vector>

#include "metrics/metric_catalog.h"

namespace occloop {

struct RegressionCheckOptions {
  std::string baseline_path;
  std::string candidate_path;
  double tolerance = 0.02;
  std::vector<std::string> metrics = {metric::kDefaultCheckMetric->name};
  bool allow_failed_runs = false;
};

struct MetricComparison {
  std::string metric;
  bool higher_is_better = false;
  double base_mean = 0, base_ci_low = 0, base_ci_high = 0;
  double cand_mean = 0, cand_ci_low = 0, cand_ci_high = 0;
  int base_n = 0, cand_n = 0;
  bool regressed = false;
  std::string verdict;  ///< "ok", "better", "worse (within noise)", "worse (within tolerance)", "REGRESSED"
};

struct RegressionCheckResult {
  /// 0: not worse beyond tolerance and noise; 1: regressed; 2: bad input.
  int exit_code = 0;
  std::string error;  ///< exit 2: one line naming the file and the key
  std::vector<MetricComparison> rows;
  int base_runs_failed = 0, cand_runs_failed = 0;
  bool failed_runs_regressed = false;
};

/// Reads both summaries and applies the rule. Never throws for bad input:
/// a missing file, malformed JSON, a missing metric or a metric without finished
/// runs gives exit_code 2 and `error`. @throws std::invalid_argument for a
/// negative tolerance or an empty metric list (caller bugs).
RegressionCheckResult CheckRegression(const RegressionCheckOptions& options);

/// The decision for one metric (exposed for tests).
bool IsRegression(const MetricComparison& c, double tolerance);

/// Side-by-side table (baseline | candidate | delta | verdict) and a last line
/// "PASS" / "REGRESSION" / the error.
std::string FormatRegressionTable(const RegressionCheckOptions& options, const RegressionCheckResult& result);

}  // namespace occloop
