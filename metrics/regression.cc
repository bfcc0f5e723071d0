#include "metrics/regression.h"

#include <nlohmann/json.hpp>

#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"

namespace occloop {

namespace {

struct MetricValues {
  bool higher_is_better = false;
  double mean = 0, ci_low = 0, ci_high = 0;
  int n = 0;
};

double Number(const nlohmann::json& m, const std::string& file, const std::string& key) {
  auto it = m.find(key.substr(key.rfind('.') + 1));
  if (it == m.end()) throw InputError(file, key, "missing key");
  if (it->is_null()) throw InputError(file, key, "is null: the metric has no finished runs");
  if (!it->is_number()) throw InputError(file, key, "expected a number, got " + it->dump());
  return it->get<double>();
}

MetricValues ReadMetric(const nlohmann::json& summary, const std::string& file, const std::string& metric) {
  if (!summary.is_object()) throw InputError(file, "", "expected a JSON object (an occloop summary.json)");
  auto ms = summary.find("metrics");
  if (ms == summary.end() || !ms->is_object()) {
    throw InputError(file, "metrics", "missing object (is this an occloop summary.json?)");
  }
  auto it = ms->find(metric);
  if (it == ms->end()) {
    std::string names;
    for (const auto& [k, v] : ms->items()) names += (names.empty() ? "" : ", ") + k;
    throw InputError(file, "metrics." + metric, "missing metric (this summary has: " + names + ")");
  }
  if (!it->is_object()) throw InputError(file, "metrics." + metric, "expected an object with mean, ci_low, ci_high");
  const std::string prefix = "metrics." + metric + ".";
  MetricValues v;
  v.mean = Number(*it, file, prefix + "mean");
  v.ci_low = Number(*it, file, prefix + "ci_low");
  v.ci_high = Number(*it, file, prefix + "ci_high");
  auto hb = it->find("higher_is_better");
  v.higher_is_better = hb != it->end() && hb->is_boolean() && hb->get<bool>();
  auto n = it->find("n");
  v.n = n != it->end() && n->is_number_integer() ? n->get<int>() : 0;
  return v;
}

int RunsFailed(const nlohmann::json& summary, const std::string& file) {
  auto it = summary.find("runs_failed");
  if (it == summary.end()) throw InputError(file, "runs_failed", "missing key");
  if (!it->is_number_integer()) throw InputError(file, "runs_failed", "expected an integer");
  return it->get<int>();
}

std::string Fmt(double x) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(4) << x;
  return os.str();
}

}  // namespace

bool IsRegression(const MetricComparison& c, double t) {
  if (!c.higher_is_better) {
    return c.cand_mean - c.base_mean > t && (c.cand_ci_low > c.base_ci_high || c.cand_ci_low > c.base_mean + t);
  }
  return c.base_mean - c.cand_mean > t && (c.cand_ci_high < c.base_ci_low || c.cand_ci_high < c.base_mean - t);
}

RegressionCheckResult CheckRegression(const RegressionCheckOptions& options) {
  if (!(options.tolerance >= 0.0)) {
    throw std::invalid_argument("CheckRegression: tolerance must be >= 0, got " + std::to_string(options.tolerance));
  }
  if (options.metrics.empty()) throw std::invalid_argument("CheckRegression: no metric to check");
  RegressionCheckResult r;
  try {
    const nlohmann::json base = ReadJsonFile(options.baseline_path);
    const nlohmann::json cand = ReadJsonFile(options.candidate_path);
    for (const std::string& metric : options.metrics) {
      const MetricValues b = ReadMetric(base, options.baseline_path, metric);
      const MetricValues c = ReadMetric(cand, options.candidate_path, metric);
      MetricComparison row;
      row.metric = metric;
      row.higher_is_better = b.higher_is_better;
      row.base_mean = b.mean;
      row.base_ci_low = b.ci_low;
      row.base_ci_high = b.ci_high;
      row.base_n = b.n;
      row.cand_mean = c.mean;
      row.cand_ci_low = c.ci_low;
      row.cand_ci_high = c.ci_high;
      row.cand_n = c.n;
      row.regressed = IsRegression(row, options.tolerance);
      const double worse = row.higher_is_better ? row.base_mean - row.cand_mean : row.cand_mean - row.base_mean;
      if (row.regressed) {
        row.verdict = "REGRESSED";
      } else if (worse > options.tolerance) {
        row.verdict = "worse (within noise)";
      } else if (worse > 0) {
        row.verdict = "worse (within tolerance)";
      } else if (worse < 0) {
        row.verdict = "better";
      } else {
        row.verdict = "ok";
      }
      r.rows.push_back(row);
    }
    r.base_runs_failed = RunsFailed(base, options.baseline_path);
    r.cand_runs_failed = RunsFailed(cand, options.candidate_path);
  } catch (const InputError& e) {
    r.exit_code = 2;
    r.error = e.what();
    r.rows.clear();
    return r;
  }
  r.failed_runs_regressed = !options.allow_failed_runs && r.cand_runs_failed > r.base_runs_failed;
  bool any = r.failed_runs_regressed;
  for (const auto& row : r.rows) any = any || row.regressed;
  r.exit_code = any ? 1 : 0;
  return r;
}

std::string FormatRegressionTable(const RegressionCheckOptions& options, const RegressionCheckResult& result) {
  std::ostringstream os;
  if (result.exit_code == 2) {
    os << "occloop check: " << result.error << "\n";
    return os.str();
  }
  os << "baseline:  " << options.baseline_path << "\n"
     << "candidate: " << options.candidate_path << "\n"
     << "tolerance: " << options.tolerance << "\n";
  os << std::left << std::setw(30) << "metric" << std::right << std::setw(30) << "baseline mean [95% CI]"
     << std::setw(30) << "candidate mean [95% CI]" << std::setw(10) << "delta" << "  verdict\n";
  for (const auto& row : result.rows) {
    const std::string b = Fmt(row.base_mean) + " [" + Fmt(row.base_ci_low) + ", " + Fmt(row.base_ci_high) + "]";
    const std::string c = Fmt(row.cand_mean) + " [" + Fmt(row.cand_ci_low) + ", " + Fmt(row.cand_ci_high) + "]";
    os << std::left << std::setw(30) << (row.metric + (row.higher_is_better ? " (+)" : " (-)")) << std::right
       << std::setw(30) << b << std::setw(30) << c << std::setw(10) << Fmt(row.cand_mean - row.base_mean) << "  "
       << row.verdict << "\n";
  }
  os << std::left << std::setw(30) << "runs_failed" << std::right << std::setw(30) << result.base_runs_failed
     << std::setw(30) << result.cand_runs_failed << std::setw(10) << (result.cand_runs_failed - result.base_runs_failed)
     << "  " << (result.failed_runs_regressed ? "REGRESSED" : "ok") << "\n";
  os << (result.exit_code == 0 ? "PASS" : "REGRESSION") << "\n";
  return os.str();
}

}  // namespace occloop
