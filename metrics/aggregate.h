// Suite aggregation (docs/metrics.md, "Aggregation"): per-suite mean and a 95 %
// bootstrap confidence interval over scenario runs for every scalar metric,
// overall and per scenario type; failed runs counted, listed and excluded.
// Deterministic: a fixed-seed bootstrap, sorted keys, numbers rounded to 1e-6,
// no timestamps or timings, so the same runs give the same bytes.
//
// summary.json schema (all keys sorted; numbers null when undefined):
//   {
//     "schema": "occloop.summary/1",
//     "bootstrap": {"confidence": 0.95, "resamples": 2000, "seed": 20240601},
//     "runs_total": N, "runs_ok": K, "runs_failed": F,
//     "failed": [{"error", "run_id", "scenario", "scenario_type", "seed"}, ...],
//     "metrics": {"<metric>": {"ci_high", "ci_low", "higher_is_better", "mean", "n"}, ...},
//     "by_type": {"<scenario_type>": {"runs_failed", "runs_ok", "metrics": {... as above}}, ...},
//     "runs": [{"run_id", "scenario", "scenario_type", "seed", "status", "error",
//               "values": {"<metric>": per-run value or null, ...}}, ...]   (input order)
//   }
// Metrics: the suite metrics of metrics/metric_catalog.h (SuiteMetrics(), in
// its order), each estimated as its declaration says: the per-run mean of a
// per-run field (bool -> 0/1), of an indicator on one (collision_rate: >= 1
// at-fault collision; ttc_violation_rate: min TTC < 0.95 s, nuPlan's bound),
// or a pooled ratio (sum of numerators over sum of denominators, the
// bootstrap resampling runs). Model-run scores are n = 0 for runs without
// them. A run whose value is null (e.g. ade_m without an expert) is left out
// of that metric's n. summary.csv's columns and the terminal tables are the
// catalog's kCsvColumns, kTerminalByTypeColumns.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace occloop {

/// One scenario run, as the runner's result.json records it.
struct RunRecord {
  std::string run_id;         ///< "<scenario>-s<seed>"
  std::string scenario;
  std::string scenario_type;  ///< situation tag used for the breakdown
  uint64_t seed = 0;
  bool ok = false;
  std::string error;          ///< one line, when !ok
  nlohmann::json metrics;     ///< ClosedLoopMetrics::ToJson(), when ok
};

struct AggregateOptions {
  int bootstrap_resamples = 2000;
  uint64_t bootstrap_seed = 20240601;
  double confidence = 0.95;
};

/// Mean and percentile bootstrap interval of the per-run values (NaN skipped).
struct Estimate {
  int n = 0;
  double mean = 0.0, ci_low = 0.0, ci_high = 0.0;  ///< NaN when n == 0
};
/// Bootstrap of the mean of `values`; deterministic given `seed`.
Estimate BootstrapMean(const std::vector<double>& values, const AggregateOptions& options, uint64_t seed);
/// Bootstrap of sum(num) / sum(den) * scale over paired per-run values.
Estimate BootstrapRatio(const std::vector<double>& num, const std::vector<double>& den, double scale,
                        const AggregateOptions& options, uint64_t seed);

/// The summary.json object (schema above). Throws nothing on odd metrics: a
/// key missing from a run's metrics counts as null for that run.
nlohmann::json BuildSuiteSummary(const std::vector<RunRecord>& runs, const AggregateOptions& options = {});

/// summary.csv: header + one row per run (input order); failed runs have
/// empty metric cells and their error.
std::string SuiteSummaryCsv(const std::vector<RunRecord>& runs);

/// A human table for the terminal from a summary built by BuildSuiteSummary.
std::string SuiteSummaryTable(const nlohmann::json& summary);

/// The suite metrics of `summary` beside those of `reference` (another
/// summary.json, e.g. the expert's on the same suite): mean [95% CI] of
/// each, and the difference of the means. For reading, not a verdict
/// (`occloop check` is the gate). Metrics missing from either, or measured
/// by neither (null means), are skipped.
std::string SuiteComparisonTable(const nlohmann::json& summary, const nlohmann::json& reference);

}  // namespace occloop
