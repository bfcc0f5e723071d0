#include "metrics/aggregate.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <map>
#include <random>
#include <sstream>

#include "core/hash.h"
#include "metrics/json_number.h"
#include "metrics/metric_catalog.h"

namespace occloop {

using metrics_json::Num;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


/// numpy's default (linear) quantile of sorted values.
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return kNaN;
  const double pos = q * (sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - lo) * (sorted[hi] - sorted[lo]);
}

Estimate FromResamples(int n, double mean, std::vector<double> stats, double confidence) {
  Estimate e;
  e.n = n;
  e.mean = mean;
  stats.erase(std::remove_if(stats.begin(), stats.end(), [](double x) { return !std::isfinite(x); }), stats.end());
  std::sort(stats.begin(), stats.end());
  const double alpha = 1.0 - confidence;
  e.ci_low = Quantile(stats, 0.5 * alpha);
  e.ci_high = Quantile(stats, 1.0 - 0.5 * alpha);
  return e;
}

/// Reads a per-run value; NaN when missing or null.
double ReadNumber(const nlohmann::json& metrics, const std::string& key) {
  if (!metrics.is_object()) return kNaN;
  auto it = metrics.find(key);
  if (it == metrics.end()) return kNaN;
  if (it->is_boolean()) return it->get<bool>() ? 1.0 : 0.0;
  if (it->is_number()) return it->get<double>();
  return kNaN;
}

double PerRunValue(const MetricDecl& d, const nlohmann::json& metrics) {
  if (d.aggregation == Aggregation::kPooled) {
    const double num = ReadNumber(metrics, d.source->name), den = ReadNumber(metrics, d.denominator->name);
    return den > 0 ? num / den * d.scale : kNaN;
  }
  const char* key = SourceOf(d).name;
  const double v = ReadNumber(metrics, key);
  if (std::isnan(v)) {
    // A TTC that was never finite is "no violation", not "unknown".
    if (d.aggregation == Aggregation::kBelow && metrics.is_object() && metrics.contains(key)) return 0.0;
    return kNaN;
  }
  switch (d.aggregation) {
    case Aggregation::kNone:
    case Aggregation::kMean:
    case Aggregation::kPooled: return v;
    case Aggregation::kAtLeastOne: return v >= 1.0 ? 1.0 : 0.0;
    case Aggregation::kBelow: return v < d.threshold ? 1.0 : 0.0;
  }
  return v;
}

Estimate EstimateMetric(const MetricDecl& d, const std::vector<const RunRecord*>& runs,
                        const AggregateOptions& options, const std::string& group) {
  const uint64_t seed = options.bootstrap_seed ^ Fnv1a64(group + "/" + d.name);
  if (d.aggregation == Aggregation::kPooled) {
    std::vector<double> num, den;
    for (const RunRecord* r : runs) {
      const double a = ReadNumber(r->metrics, d.source->name), b = ReadNumber(r->metrics, d.denominator->name);
      if (std::isnan(a) || std::isnan(b)) continue;
      num.push_back(a);
      den.push_back(b);
    }
    return BootstrapRatio(num, den, d.scale, options, seed);
  }
  std::vector<double> values;
  for (const RunRecord* r : runs) values.push_back(PerRunValue(d, r->metrics));
  return BootstrapMean(values, options, seed);
}

nlohmann::json MetricsJson(const std::vector<const RunRecord*>& ok_runs, const AggregateOptions& options,
                           const std::string& group) {
  nlohmann::json out = nlohmann::json::object();
  for (const MetricDecl* d : SuiteMetrics()) {
    const Estimate e = EstimateMetric(*d, ok_runs, options, group);
    out[d->name] = {{"n", e.n},
                    {"mean", Num(e.mean)},
                    {"ci_low", Num(e.ci_low)},
                    {"ci_high", Num(e.ci_high)},
                    {"higher_is_better", d->higher_is_better}};
  }
  return out;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string FormatNumber(double x) {
  if (!std::isfinite(x)) return "";
  const double r = metrics_json::Round6(x);
  if (std::abs(r) < 1e15 && r == std::floor(r)) return std::to_string(static_cast<long long>(r));
  return Num(r).dump();
}

std::string Fixed(const nlohmann::json& v, int precision) {
  if (!v.is_number()) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(precision) << v.get<double>();
  return os.str();
}

}  // namespace

Estimate BootstrapMean(const std::vector<double>& all_values, const AggregateOptions& options, uint64_t seed) {
  std::vector<double> values;
  for (double v : all_values) {
    if (std::isfinite(v)) values.push_back(v);
  }
  const int n = static_cast<int>(values.size());
  if (n == 0) return {0, kNaN, kNaN, kNaN};
  double sum = 0.0;
  for (double v : values) sum += v;
  std::mt19937_64 rng(seed);
  std::vector<double> stats(options.bootstrap_resamples);
  for (double& s : stats) {
    double acc = 0.0;
    for (int i = 0; i < n; ++i) acc += values[rng() % static_cast<uint64_t>(n)];
    s = acc / n;
  }
  return FromResamples(n, sum / n, std::move(stats), options.confidence);
}

Estimate BootstrapRatio(const std::vector<double>& num, const std::vector<double>& den, double scale,
                        const AggregateOptions& options, uint64_t seed) {
  const int n = static_cast<int>(std::min(num.size(), den.size()));
  if (n == 0) return {0, kNaN, kNaN, kNaN};
  double sn = 0.0, sd = 0.0;
  for (int i = 0; i < n; ++i) { sn += num[i]; sd += den[i]; }
  std::mt19937_64 rng(seed);
  std::vector<double> stats(options.bootstrap_resamples);
  for (double& s : stats) {
    double a = 0.0, b = 0.0;
    for (int i = 0; i < n; ++i) {
      const size_t k = rng() % static_cast<uint64_t>(n);
      a += num[k];
      b += den[k];
    }
    s = b > 0 ? a / b * scale : kNaN;
  }
  return FromResamples(n, sd > 0 ? sn / sd * scale : kNaN, std::move(stats), options.confidence);
}

nlohmann::json BuildSuiteSummary(const std::vector<RunRecord>& runs, const AggregateOptions& options) {
  nlohmann::json j;
  j["schema"] = "occloop.summary/1";
  j["bootstrap"] = {{"resamples", options.bootstrap_resamples},
                    {"seed", options.bootstrap_seed},
                    {"confidence", Num(options.confidence)}};
  std::vector<const RunRecord*> ok;
  std::map<std::string, std::vector<const RunRecord*>> ok_by_type;
  std::map<std::string, int> failed_by_type;
  nlohmann::json failed = nlohmann::json::array();
  nlohmann::json rows = nlohmann::json::array();
  for (const RunRecord& r : runs) {
    ok_by_type[r.scenario_type];  // every type appears, even with only failed runs
    if (r.ok) {
      ok.push_back(&r);
      ok_by_type[r.scenario_type].push_back(&r);
    } else {
      ++failed_by_type[r.scenario_type];
      failed.push_back({{"run_id", r.run_id},
                        {"scenario", r.scenario},
                        {"scenario_type", r.scenario_type},
                        {"seed", r.seed},
                        {"error", r.error}});
    }
    nlohmann::json values = nlohmann::json::object();
    if (r.ok) {
      for (const MetricDecl* d : SuiteMetrics()) values[d->name] = Num(PerRunValue(*d, r.metrics));
    }
    rows.push_back({{"run_id", r.run_id},
                    {"scenario", r.scenario},
                    {"scenario_type", r.scenario_type},
                    {"seed", r.seed},
                    {"status", r.ok ? "ok" : "failed"},
                    {"error", r.error},
                    {"values", std::move(values)}});
  }
  j["runs_total"] = static_cast<int>(runs.size());
  j["runs_ok"] = static_cast<int>(ok.size());
  j["runs_failed"] = static_cast<int>(runs.size() - ok.size());
  j["failed"] = std::move(failed);
  j["metrics"] = MetricsJson(ok, options, "");
  nlohmann::json by_type = nlohmann::json::object();
  for (const auto& [type, type_runs] : ok_by_type) {
    by_type[type] = {{"runs_ok", static_cast<int>(type_runs.size())},
                     {"runs_failed", failed_by_type[type]},
                     {"metrics", MetricsJson(type_runs, options, type)}};
  }
  j["by_type"] = std::move(by_type);
  j["runs"] = std::move(rows);
  return j;
}

std::string SuiteSummaryCsv(const std::vector<RunRecord>& runs) {
  std::ostringstream os;
  os << "run_id,scenario,scenario_type,seed,status,error";
  for (const MetricDecl* c : metric::kCsvColumns) os << "," << c->name;
  os << "\n";
  for (const RunRecord& r : runs) {
    os << CsvField(r.run_id) << "," << CsvField(r.scenario) << "," << CsvField(r.scenario_type) << "," << r.seed
       << "," << (r.ok ? "ok" : "failed") << "," << CsvField(r.error);
    for (const MetricDecl* c : metric::kCsvColumns) {
      os << ",";
      if (r.ok) os << FormatNumber(ReadNumber(r.metrics, c->name));
    }
    os << "\n";
  }
  return os.str();
}

std::string SuiteSummaryTable(const nlohmann::json& summary) {
  std::ostringstream os;
  os << "runs: " << summary.value("runs_ok", 0) << " ok, " << summary.value("runs_failed", 0) << " failed\n";
  if (summary.contains("failed")) {
    for (const auto& f : summary["failed"]) {
      os << "  FAILED " << f.value("run_id", std::string()) << ": " << f.value("error", std::string()) << "\n";
    }
  }
  os << std::left << std::setw(32) << "metric" << std::right << std::setw(12) << "mean" << std::setw(26)
     << "95% CI" << std::setw(6) << "n" << "\n";
  if (summary.contains("metrics")) {
    for (const MetricDecl* d : SuiteMetrics()) {
      if (!summary["metrics"].contains(d->name)) continue;
      const auto& m = summary["metrics"][d->name];
      const std::string ci = "[" + Fixed(m["ci_low"], 4) + ", " + Fixed(m["ci_high"], 4) + "]";
      os << std::left << std::setw(32) << d->name << std::right << std::setw(12) << Fixed(m["mean"], 4)
         << std::setw(26) << ci << std::setw(6) << m.value("n", 0) << "\n";
    }
  }
  if (summary.contains("by_type") && !summary["by_type"].empty()) {
    // Each column two wider than its metric's name.
    auto width = [](const MetricDecl* d) { return static_cast<int>(std::strlen(d->name)) + 2; };
    os << "\n" << std::left << std::setw(32) << "scenario type" << std::right << std::setw(6) << "runs";
    for (const MetricDecl* d : metric::kTerminalByTypeColumns) os << std::setw(width(d)) << d->name;
    os << "\n";
    for (const auto& [type, t] : summary["by_type"].items()) {
      const auto& m = t["metrics"];
      os << std::left << std::setw(32) << type << std::right << std::setw(6) << t.value("runs_ok", 0);
      for (const MetricDecl* d : metric::kTerminalByTypeColumns) os << std::setw(width(d)) << Fixed(m[d->name]["mean"], 3);
      os << "\n";
    }
  }
  return os.str();
}

std::string SuiteComparisonTable(const nlohmann::json& summary, const nlohmann::json& reference) {
  auto label = [](const nlohmann::json& s) {
    return s.value("planner", std::string("?")) + " (" + std::to_string(s.value("runs_ok", 0)) + " runs)";
  };
  auto cell = [](const nlohmann::json& m) {
    return Fixed(m["mean"], 4) + " [" + Fixed(m["ci_low"], 3) + ", " + Fixed(m["ci_high"], 3) + "]";
  };
  std::ostringstream os;
  os << "\nthis run: " << label(summary) << "\nreference: " << label(reference) << "\n";
  os << std::left << std::setw(32) << "metric" << std::right << std::setw(28) << "this run [95% CI]"
     << std::setw(28) << "reference [95% CI]" << std::setw(10) << "delta" << "\n";
  if (!summary.contains("metrics") || !reference.contains("metrics")) return os.str();
  const nlohmann::json& a = summary["metrics"];
  const nlohmann::json& b = reference["metrics"];
  for (const MetricDecl* dp : SuiteMetrics()) {
    const MetricDecl& d = *dp;
    if (!a.contains(d.name) || !b.contains(d.name)) continue;
    const nlohmann::json& ma = a[d.name];
    const nlohmann::json& mb = b[d.name];
    if (!ma["mean"].is_number() && !mb["mean"].is_number()) continue;  // measured by neither
    const bool both = ma["mean"].is_number() && mb["mean"].is_number();
    const std::string delta = both ? Fixed(ma["mean"].get<double>() - mb["mean"].get<double>(), 4) : "-";
    os << std::left << std::setw(32) << (std::string(d.name) + (d.higher_is_better ? " (+)" : " (-)")) << std::right
       << std::setw(28) << cell(ma) << std::setw(28) << cell(mb) << std::setw(10) << delta << "\n";
  }
  return os.str();
}

}  // namespace occloop
