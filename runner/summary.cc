#include "runner/summary.h"

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <vector>

#include "core/io.h"
#include "metrics/aggregate.h"
#include "metrics/metric_catalog.h"

namespace occloop {

namespace fs = std::filesystem;

namespace {

/// The one place results become metrics/aggregate.h's input.
std::vector<RunRecord> ToRunRecords(const std::vector<EpisodeResult>& results) {
  std::vector<RunRecord> records;
  records.reserve(results.size());
  for (const EpisodeResult& r : results) {
    RunRecord rec;
    rec.run_id = r.id.run_id;
    rec.scenario = r.id.scenario;
    rec.scenario_type = r.id.scenario_type;
    rec.seed = r.id.seed;
    rec.ok = r.ok;
    rec.error = r.error;
    rec.metrics = r.ok ? r.metrics : nlohmann::json(nullptr);
    records.push_back(std::move(rec));
  }
  return records;
}

std::string Cell(const nlohmann::json& values, const char* key, int precision) {
  if (!values.is_object() || !values.contains(key)) return "";
  const nlohmann::json& v = values.at(key);
  if (!v.is_number()) return "-";
  char buf[64];
  if (v.is_number_integer()) {
    std::snprintf(buf, sizeof(buf), "%lld", v.get<long long>());
  } else {
    std::snprintf(buf, sizeof(buf), "%.*f", precision, v.get<double>());
  }
  return buf;
}

/// One line of the per-run table: run and status, then the catalog's
/// kTerminalRunColumns (`cells`, in its order).
std::string RunLine(const std::string& run, const std::string& status, const std::vector<std::string>& cells) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%-34s %-7s", run.c_str(), status.c_str());
  std::string line = buf;
  for (size_t i = 0; i < cells.size(); ++i) {
    std::snprintf(buf, sizeof(buf), " %*s", metric::kTerminalRunColumns[i].width, cells[i].c_str());
    line += buf;
  }
  return line + "\n";
}

}  // namespace


nlohmann::json BuildSummary(const std::string& suite_name, const std::string& planner,
                            const std::vector<EpisodeResult>& results) {
  nlohmann::json summary = BuildSuiteSummary(ToRunRecords(results));
  summary["suite"] = suite_name;
  summary["planner"] = planner;
  return summary;
}

std::string SummaryCsv(const std::vector<EpisodeResult>& results) { return SuiteSummaryCsv(ToRunRecords(results)); }

std::string SummaryTable(const nlohmann::json& summary) {
  std::ostringstream os;
  std::vector<std::string> headers;
  for (const metric::TerminalColumn& c : metric::kTerminalRunColumns) headers.push_back(c.header);
  os << RunLine("run", "status", headers);
  for (const nlohmann::json& row : summary.at("runs")) {
    const nlohmann::json values = row.value("values", nlohmann::json(nullptr));
    std::vector<std::string> cells;
    for (const metric::TerminalColumn& c : metric::kTerminalRunColumns) {
      cells.push_back(Cell(values, c.metric->name, c.precision));
    }
    os << RunLine(row.at("run_id").get<std::string>(), row.at("status").get<std::string>(), cells);
  }
  os << "\n" << summary.value("suite", std::string()) << " / " << summary.value("planner", std::string()) << "\n";
  os << SuiteSummaryTable(summary);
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
