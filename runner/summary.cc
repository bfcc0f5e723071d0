#include "runner/summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/io.h"
#include "metrics/json_number.h"

namespace occloop {

namespace fs = std::filesystem;
using metrics_json::Num;

namespace {

/// The per-run metrics the summary reports, in column order.
const std::vector<std::string>& SummaryMetricKeys() {
  static const std::vector<std::string> keys = {
      "at_fault_collisions", "collision_count",   "distance_driven_m", "progress_m",          "progress_ratio",
      "route_completion",    "offroad_events",    "offroad_time_s",    "red_light_violations", "min_ttc_s",
      "ade_m",               "fde_m",             "max_abs_accel_mps2", "max_abs_jerk_mps3",  "gate_rejections",
      "emergency_stops",     "driving_score",     "duration_s"};
  return keys;
}

double MetricOrNaN(const EpisodeResult& r, const std::string& key) {
  if (!r.ok || !r.metrics.is_object()) return std::nan("");
  auto it = r.metrics.find(key);
  if (it == r.metrics.end() || !it->is_number()) return std::nan("");
  return it->get<double>();
}

bool MetricBool(const EpisodeResult& r, const std::string& key) {
  if (!r.ok || !r.metrics.is_object()) return false;
  auto it = r.metrics.find(key);
  return it != r.metrics.end() && it->is_boolean() && it->get<bool>();
}

/// Mean over the finite values, with the count used.
nlohmann::json MeanOf(const std::vector<double>& values) {
  double sum = 0.0;
  int n = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    ++n;
  }
  return {{"mean", n > 0 ? Num(sum / n) : nlohmann::json(nullptr)}, {"n", n}};
}

/// The one place the suite aggregate is computed (over the runs that finished).
nlohmann::json Aggregate(const std::vector<const EpisodeResult*>& runs) {
  nlohmann::json j;
  std::vector<const EpisodeResult*> ok;
  for (const EpisodeResult* r : runs)
    if (r->ok) ok.push_back(r);
  j["runs"] = static_cast<int>(runs.size());
  j["ok"] = static_cast<int>(ok.size());
  j["failed"] = static_cast<int>(runs.size() - ok.size());
  std::vector<double> collided, offroad, comfortable;
  double at_fault = 0.0, driven_m = 0.0;
  for (const EpisodeResult* r : ok) {
    const double c = MetricOrNaN(*r, "at_fault_collisions");
    collided.push_back(c > 0 ? 1.0 : 0.0);
    offroad.push_back(MetricBool(*r, "offroad") ? 1.0 : 0.0);
    comfortable.push_back(MetricBool(*r, "comfortable") ? 1.0 : 0.0);
    if (std::isfinite(c)) at_fault += c;
    const double d = MetricOrNaN(*r, "distance_driven_m");
    if (std::isfinite(d)) driven_m += d;
  }
  nlohmann::json m;
  m["collision_rate"] = MeanOf(collided);
  m["offroad_rate"] = MeanOf(offroad);
  m["comfort_rate"] = MeanOf(comfortable);
  for (const std::string& key : SummaryMetricKeys()) {
    std::vector<double> v;
    for (const EpisodeResult* r : ok) v.push_back(MetricOrNaN(*r, key));
    m[key] = MeanOf(v);
  }
  j["metrics"] = std::move(m);
  j["at_fault_collisions_per_100km"] = driven_m > 0 ? Num(at_fault / (driven_m / 1e5)) : nlohmann::json(nullptr);
  return j;
}

std::string FormatNumber(const nlohmann::json& v, int precision = 3) {
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (!v.is_number()) return "";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", precision, v.get<double>());
  return buf;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

nlohmann::json MetricValue(const EpisodeResult& r, const std::string& key) {
  if (!r.ok || !r.metrics.is_object() || !r.metrics.contains(key)) return nullptr;
  return r.metrics.at(key);
}

}  // namespace

nlohmann::json BuildSummary(const std::string& suite_name, const std::string& planner,
                            const std::vector<EpisodeResult>& results) {
  nlohmann::json j;
  j["suite"] = suite_name;
  j["planner"] = planner;
  std::vector<const EpisodeResult*> all;
  std::map<std::string, std::vector<const EpisodeResult*>> by_type;
  nlohmann::json failed = nlohmann::json::array();
  nlohmann::json rows = nlohmann::json::array();
  for (const EpisodeResult& r : results) {
    all.push_back(&r);
    by_type[r.id.scenario_type].push_back(&r);
    if (!r.ok) failed.push_back({{"run_id", r.id.run_id}, {"error", r.error}});
    nlohmann::json row;
    row["index"] = r.id.index;
    row["run_id"] = r.id.run_id;
    row["scenario"] = r.id.scenario;
    row["scenario_type"] = r.id.scenario_type;
    row["seed"] = r.id.seed;
    row["status"] = r.ok ? "ok" : "failed";
    for (const std::string& key : SummaryMetricKeys()) row[key] = MetricValue(r, key);
    row["offroad"] = MetricValue(r, "offroad");
    row["comfortable"] = MetricValue(r, "comfortable");
    rows.push_back(std::move(row));
  }
  j["overall"] = Aggregate(all);
  nlohmann::json types = nlohmann::json::object();
  for (const auto& [type, runs] : by_type) types[type] = Aggregate(runs);
  j["by_scenario_type"] = std::move(types);
  j["failed_runs"] = std::move(failed);
  j["runs"] = std::move(rows);
  return j;
}

std::string SummaryCsv(const std::vector<EpisodeResult>& results) {
  std::ostringstream os;
  os << "index,run_id,scenario,scenario_type,seed,planner,status";
  for (const std::string& key : SummaryMetricKeys()) os << "," << key;
  os << ",offroad,comfortable,error\n";
  for (const EpisodeResult& r : results) {
    os << r.id.index << "," << CsvField(r.id.run_id) << "," << CsvField(r.id.scenario) << ","
       << CsvField(r.id.scenario_type) << "," << r.id.seed << "," << CsvField(r.id.planner) << ","
       << (r.ok ? "ok" : "failed");
    for (const std::string& key : SummaryMetricKeys()) os << "," << FormatNumber(MetricValue(r, key), 6);
    os << "," << FormatNumber(MetricValue(r, "offroad")) << "," << FormatNumber(MetricValue(r, "comfortable")) << ","
       << CsvField(r.error) << "\n";
  }
  return os.str();
}

std::string SummaryTable(const nlohmann::json& summary) {
  std::ostringstream os;
  char line[512];
  const char* kRowFormat = "%-32s %-7s %9s %9s %10s %8s %8s\n";
  std::snprintf(line, sizeof(line), kRowFormat, "run", "status", "collide", "progress", "completion", "score", "ADE m");
  os << line;
  for (const nlohmann::json& row : summary.at("runs")) {
    std::snprintf(line, sizeof(line), kRowFormat, row.at("run_id").get<std::string>().c_str(),
                  row.at("status").get<std::string>().c_str(), FormatNumber(row.at("at_fault_collisions")).c_str(),
                  FormatNumber(row.at("progress_ratio"), 2).c_str(), FormatNumber(row.at("route_completion"), 2).c_str(),
                  FormatNumber(row.at("driving_score"), 2).c_str(), FormatNumber(row.at("ade_m"), 2).c_str());
    os << line;
  }
  const nlohmann::json& overall = summary.at("overall");
  const nlohmann::json& m = overall.at("metrics");
  os << "\n" << summary.at("suite").get<std::string>() << " / " << summary.at("planner").get<std::string>() << ": "
     << overall.at("ok").get<int>() << " of " << overall.at("runs").get<int>() << " runs ok, "
     << overall.at("failed").get<int>() << " failed\n";
  auto mean = [&](const char* key, int precision) { return FormatNumber(m.at(key).at("mean"), precision); };
  os << "  collision rate " << mean("collision_rate", 3) << ", at-fault per 100 km "
     << FormatNumber(overall.at("at_fault_collisions_per_100km"), 1) << ", progress ratio "
     << mean("progress_ratio", 3) << ", route completion " << mean("route_completion", 3) << ", driving score "
     << mean("driving_score", 3) << ", ADE " << mean("ade_m", 2) << " m\n";
  for (const nlohmann::json& f : summary.at("failed_runs")) {
    os << "  failed " << f.at("run_id").get<std::string>() << ": " << f.at("error").get<std::string>() << "\n";
  }
  return os.str();
}

nlohmann::json WriteSummaryFiles(const std::string& out_dir, const std::string& suite_name,
                                 const std::string& planner, const std::vector<EpisodeResult>& results) {
  nlohmann::json summary = BuildSummary(suite_name, planner, results);
  WriteJsonFileAtomic((fs::path(out_dir) / "summary.json").string(), summary);
  WriteFileAtomic((fs::path(out_dir) / "summary.csv").string(), SummaryCsv(results));
  return summary;
}

}  // namespace occloop
