#include "runner/comparison.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/io.h"
#include "metrics/aggregate.h"
#include "plot/svg.h"
#include "runner/report.h"
#include "runner/results.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using plot::Escape;

constexpr uint64_t kPairedBootstrapSeed = 20240601;

struct Batch {
  std::string dir;    ///< the run folder (or the folder of a bare summary.json)
  std::string label;
  std::string suite;
  std::string perception = "&ndash;";
  bool has_report = false;
  nlohmann::json summary;
  std::map<std::string, const nlohmann::json*> run_by_id;  // ok runs of summary["runs"]
};

/// A run folder, or a summary.json on its own (a committed baseline).
Batch LoadBatch(const std::string& path) {
  Batch b;
  const bool bare = fs::is_regular_file(path);
  b.dir = bare ? fs::path(path).parent_path().string() : path;
  const std::string summary_path = bare ? path : (fs::path(path) / "summary.json").string();
  const std::optional<RunConfig> c = bare ? std::nullopt : ReadRunConfig(path);
  if (!bare && !c) throw InputError((fs::path(path) / "run.yaml").string(), "", "missing: not a run folder of `occloop run`");
  if (!FileExists(summary_path)) throw InputError(summary_path, "", "missing: the batch has not finished");
  b.summary = ReadJsonFile(summary_path);
  if (!b.summary.is_object() || !b.summary.contains("metrics") || !b.summary.contains("runs") ||
      !b.summary["runs"].is_array()) {
    throw InputError(summary_path, "metrics", "a summary.json of `occloop run` (with \"metrics\" and \"runs\")");
  }
  if (c) {
    b.label = c->planner + (c->model.empty() ? "" : " " + ModelSpecLabel(c->model));
    b.suite = c->suite_name;
    b.perception = Escape(c->perception);
    b.has_report = FileExists((fs::path(path) / "report.html").string());
  } else {
    b.label = b.summary.value("planner", std::string("?")) + " (" + fs::path(b.dir).filename().string() + ")";
    b.suite = b.summary.value("suite", std::string());
  }
  return b;
}

void IndexRuns(Batch* b) {
  for (const auto& r : b->summary["runs"]) {
    if (r.value("status", std::string()) == "ok") b->run_by_id[r.value("run_id", std::string())] = &r;
  }
}

double Value(const nlohmann::json& run, const std::string& metric) {
  const nlohmann::json& v = run.value("values", nlohmann::json::object());
  auto it = v.find(metric);
  return it != v.end() && it->is_number() ? it->get<double>() : std::nan("");
}

std::string Num(double v) { return HtmlNumber(nlohmann::json(v)); }

std::string MeanCi(const nlohmann::json& stats) {
  auto num = [&](const char* k) { return stats.contains(k) && stats[k].is_number() ? stats[k].get<double>() : std::nan(""); };
  if (!std::isfinite(num("mean"))) return "&ndash;";
  return Num(num("mean")) + " [" + Num(num("ci_low")) + ", " + Num(num("ci_high")) + "]";
}

/// Paired differences (b - a) of `metric` over the runs ok in both, of
/// scenario type `type` ("" = all).
Estimate PairedDifference(const Batch& a, const Batch& b, const std::string& metric, const std::string& type,
                          std::vector<double>* diffs) {
  diffs->clear();
  for (const auto& [id, ra] : a.run_by_id) {
    auto it = b.run_by_id.find(id);
    if (it == b.run_by_id.end()) continue;
    if (!type.empty() && ra->value("scenario_type", std::string()) != type) continue;
    const double d = Value(*it->second, metric) - Value(*ra, metric);
    if (std::isfinite(d)) diffs->push_back(d);
  }
  return BootstrapMean(*diffs, AggregateOptions{}, kPairedBootstrapSeed);
}

std::string DiffCell(const Estimate& e) {
  if (e.n == 0) return "<td>&ndash;</td>";
  const bool excludes_zero = e.ci_low > 0.0 || e.ci_high < 0.0;
  return std::string("<td") + (excludes_zero ? " class=\"sig\"" : "") + ">" + Num(e.mean) + " [" + Num(e.ci_low) + ", " +
         Num(e.ci_high) + "] (n " + std::to_string(e.n) + ")</td>";
}

std::vector<std::string> ScenarioTypes(const std::vector<Batch>& batches) {
  std::set<std::string> types;
  for (const Batch& b : batches) {
    for (const auto& [id, r] : b.run_by_id) types.insert(r->value("scenario_type", std::string()));
  }
  return {types.begin(), types.end()};
}

std::string BatchesTable(const std::vector<Batch>& batches, const std::string& out_dir) {
  std::string h = "<table>\n<tr><th class=\"l\">batch</th><th class=\"l\">folder</th><th class=\"l\">perception</th>"
                  "<th>runs ok</th><th>runs failed</th></tr>\n";
  for (size_t i = 0; i < batches.size(); ++i) {
    const Batch& b = batches[i];
    std::string folder = Escape(b.dir);
    if (b.has_report) {
      std::error_code ec;
      const fs::path rel = fs::relative(fs::path(b.dir) / "report.html", out_dir, ec);
      folder = "<a href=\"" + Escape(ec ? (fs::path(b.dir) / "report.html").string() : rel.string()) + "\">" + folder + "</a>";
    }
    h += "<tr><td class=\"l\">" + std::string(1, static_cast<char>('A' + i)) + ": " + Escape(b.label) +
         (i == 0 ? " (reference)" : "") + "</td><td class=\"l\">" + folder + "</td><td class=\"l\">" + b.perception +
         "</td><td>" + std::to_string(b.summary.value("runs_ok", 0)) + "</td><td>" +
         std::to_string(b.summary.value("runs_failed", 0)) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

// The metrics that any batch measured (n > 0), in summary order.
std::vector<std::string> MeasuredMetrics(const std::vector<Batch>& batches) {
  std::vector<std::string> out;
  for (auto it = batches[0].summary["metrics"].begin(); it != batches[0].summary["metrics"].end(); ++it) {
    for (const Batch& b : batches) {
      const nlohmann::json& m = b.summary["metrics"].value(it.key(), nlohmann::json::object());
      if (m.value("n", 0) > 0) {
        out.push_back(it.key());
        break;
      }
    }
  }
  return out;
}

std::string SuiteTable(const std::vector<Batch>& batches, const std::vector<std::string>& metrics) {
  std::string h = "<table>\n<tr><th class=\"l\">metric</th><th class=\"l\">better</th>";
  for (size_t i = 0; i < batches.size(); ++i) h += "<th>" + std::string(1, static_cast<char>('A' + i)) + " mean [95% CI]</th>";
  for (size_t i = 1; i < batches.size(); ++i) h += "<th>" + std::string(1, static_cast<char>('A' + i)) + " &minus; A paired</th>";
  h += "</tr>\n";
  std::vector<double> diffs;
  for (const std::string& metric : metrics) {
    const nlohmann::json& ref = batches[0].summary["metrics"].value(metric, nlohmann::json::object());
    h += "<tr><td class=\"l\">" + Escape(metric) + "</td><td class=\"l\">" + (ref.value("higher_is_better", false) ? "higher" : "lower") +
         "</td>";
    for (const Batch& b : batches) h += "<td>" + MeanCi(b.summary["metrics"].value(metric, nlohmann::json::object())) + "</td>";
    for (size_t i = 1; i < batches.size(); ++i) h += DiffCell(PairedDifference(batches[0], batches[i], metric, "", &diffs));
    h += "</tr>\n";
  }
  return h + "</table>\n";
}

std::string MetricByType(const std::vector<Batch>& batches, const std::string& metric, const std::vector<std::string>& types) {
  std::string h = "<h3>" + Escape(metric) + "</h3>\n<table>\n<tr><th class=\"l\">scenario type</th>";
  for (size_t i = 0; i < batches.size(); ++i) h += "<th>" + std::string(1, static_cast<char>('A' + i)) + " mean [95% CI]</th>";
  for (size_t i = 1; i < batches.size(); ++i) h += "<th>" + std::string(1, static_cast<char>('A' + i)) + " &minus; A paired</th>";
  h += "</tr>\n";
  std::vector<plot::IntervalRow> rows;
  std::vector<double> diffs;
  for (size_t i = 1; i < batches.size(); ++i) {
    const Estimate e = PairedDifference(batches[0], batches[i], metric, "", &diffs);
    rows.push_back({std::string(1, static_cast<char>('A' + i)) + " - A: all", diffs, e.mean, e.ci_low, e.ci_high});
  }
  for (const std::string& type : types) {
    h += "<tr><td class=\"l\">" + Escape(type) + "</td>";
    for (const Batch& b : batches) {
      const nlohmann::json stats =
          b.summary["by_type"].value(type, nlohmann::json::object()).value("metrics", nlohmann::json::object()).value(metric, nlohmann::json::object());
      h += "<td>" + MeanCi(stats) + "</td>";
    }
    for (size_t i = 1; i < batches.size(); ++i) {
      const Estimate e = PairedDifference(batches[0], batches[i], metric, type, &diffs);
      h += DiffCell(e);
      rows.push_back({std::string(1, static_cast<char>('A' + i)) + " - A: " + type, diffs, e.mean, e.ci_low, e.ci_high});
    }
    h += "</tr>\n";
  }
  h += "</table>\n";
  if (batches.size() > 1) {
    plot::PlotFrame f;
    f.title = "Paired differences of " + metric + " (dots: one scenario run each)";
    f.width_px = 760;
    h += plot::IntervalPlot(f, rows, 0.0) + "\n";
  }
  return h;
}

}  // namespace

std::string ComparisonHtml(const std::vector<std::string>& run_dirs, const std::string& out_dir) {
  if (run_dirs.empty()) throw std::invalid_argument("a comparison needs at least one run folder");
  std::vector<Batch> batches;
  batches.reserve(run_dirs.size());
  for (const std::string& d : run_dirs) batches.push_back(LoadBatch(d));
  for (Batch& b : batches) IndexRuns(&b);
  for (size_t i = 1; i < batches.size(); ++i) {
    if (batches[i].suite != batches[0].suite) {
      throw InputError(run_dirs[i], "suite",
                       "the suite of " + run_dirs[0] + " (\"" + batches[0].suite + "\"), got \"" + batches[i].suite + "\"");
    }
  }
  const std::vector<std::string> metrics = MeasuredMetrics(batches);
  const std::vector<std::string> types = ScenarioTypes(batches);
  std::string h = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>occloop: comparison on " +
                  Escape(batches[0].suite) + "</title>\n<style>body{font-family:sans-serif;margin:1.5em}"
                  "table{border-collapse:collapse;margin-bottom:1.2em}td,th{border:1px solid #bbb;padding:2px 6px;"
                  "text-align:right}th{background:#eee}td.l,th.l{text-align:left}td.sig{background:#ffe9a8}"
                  "svg.plot{display:block;margin:0.6em 0}</style></head><body>\n";
  h += "<h1>Comparison on " + Escape(batches[0].suite) + "</h1>\n" + BatchesTable(batches, out_dir);
  h += "<p>Paired differences: runs paired by scenario and seed (only runs ok in both), mean and 95 % bootstrap CI "
       "over the pairs; highlighted where the CI excludes 0.</p>\n";
  h += "<h2>Suite metrics</h2>\n" + SuiteTable(batches, metrics);
  h += "<h2>Per scenario type</h2>\n";
  for (const std::string& metric : metrics) h += MetricByType(batches, metric, types);
  return h + "</body></html>\n";
}

std::string WriteComparison(const std::vector<std::string>& run_dirs, const std::string& out_dir) {
  MakeDirs(out_dir);
  const std::string path = (fs::path(out_dir) / "index.html").string();
  WriteFileAtomic(path, ComparisonHtml(run_dirs, out_dir));
  return path;
}

}  // namespace occloop
