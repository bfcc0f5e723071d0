#include "runner/report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/io.h"
#include "metrics/metric_catalog.h"
#include "plot/svg.h"
#include "runner/scenario_page.h"

namespace occloop {

namespace {

nlohmann::json Get(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object()) return nullptr;
  auto it = j.find(key);
  return it == j.end() ? nlohmann::json(nullptr) : *it;
}

double Value(const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }

/// One interval row: the per-run values of `metric` among `runs` of `type`
/// ("" = all), and the summary's mean and CI from `stats`.
plot::IntervalRow MetricRow(const std::string& label, const nlohmann::json& runs, const std::string& metric,
                            const std::string& type, const nlohmann::json& stats) {
  plot::IntervalRow row;
  row.label = label;
  if (runs.is_array()) {
    for (const auto& r : runs) {
      if (!type.empty() && r.value("scenario_type", std::string()) != type) continue;
      row.values.push_back(Value(Get(Get(r, "values"), metric)));
    }
  }
  row.mean = Value(Get(stats, "mean"));
  row.low = Value(Get(stats, "ci_low"));
  row.high = Value(Get(stats, "ci_high"));
  return row;
}

/// Each metric's distribution over the runs, overall and per scenario type,
/// with the 95 % CIs of summary.json (metrics with no value in any run are left out).
std::string SuitePlots(const nlohmann::json& summary) {
  const nlohmann::json metrics = Get(summary, "metrics");
  const nlohmann::json by_type = Get(summary, "by_type");
  const nlohmann::json runs = Get(summary, "runs");
  if (!metrics.is_object()) return "";
  std::string h = "<h2>Suite plots</h2>\n<p>Dots: one run each; bar: the mean with its 95 % bootstrap CI; overall, "
                  "then per scenario type.</p>\n<div class=\"plots\">\n";
  for (auto it = metrics.begin(); it != metrics.end(); ++it) {
    if (!Get(it.value(), "n").is_number() || Get(it.value(), "n").get<int>() == 0) continue;
    std::vector<plot::IntervalRow> rows = {MetricRow("all runs", runs, it.key(), "", it.value())};
    if (by_type.is_object()) {
      for (auto t = by_type.begin(); t != by_type.end(); ++t) {
        rows.push_back(MetricRow(t.key(), runs, it.key(), t.key(), Get(Get(t.value(), "metrics"), it.key())));
      }
    }
    plot::PlotFrame f;
    f.title = it.key() + " (" + (Get(it.value(), "higher_is_better").is_boolean() &&
                                         Get(it.value(), "higher_is_better").get<bool>() ? "higher" : "lower") +
              " is better)";
    f.width_px = 560;
    h += plot::IntervalPlot(f, rows) + "\n";
  }
  return h + "</div>\n";
}

}  // namespace

std::string HtmlNumber(const nlohmann::json& v, int precision) {
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (!v.is_number()) return "&ndash;";
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "&ndash;";
  char buf[64];
  if (v.is_number_integer()) {
    std::snprintf(buf, sizeof(buf), "%lld", static_cast<long long>(v.get<int64_t>()));
  } else {
    std::snprintf(buf, sizeof(buf), "%.*f", precision, x);
  }
  return buf;
}

std::string ReportHtml(const std::string& out_dir, const RunConfig& config, const nlohmann::json& summary,
                       const std::vector<EpisodeResult>& results) {
  std::string h;
  h += "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>occloop: " + plot::Escape(config.suite_name) + " / " +
       plot::Escape(config.planner) + "</title>\n";
  h += "<style>body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;margin-bottom:1.5em}"
       "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}"
       "tr.failed{background:#fdd}.plots{display:flex;flex-wrap:wrap;gap:0 12px}</style></head><body>\n";
  h += "<h1>occloop: " + plot::Escape(config.suite_name) + "</h1>\n<table>\n";
  auto row2 = [&](const std::string& k, const std::string& v) {
    h += "<tr><th class=\"l\">" + k + "</th><td class=\"l\">" + plot::Escape(v) + "</td></tr>\n";
  };
  row2("planner", config.planner);
  row2("perception", config.perception);
  row2("model", config.model.empty() ? "none" : config.model);
  row2("runs", std::to_string(Get(summary, "runs_ok").is_number() ? Get(summary, "runs_ok").get<int>() : 0) + " ok, " +
                   std::to_string(Get(summary, "runs_failed").is_number() ? Get(summary, "runs_failed").get<int>() : 0) +
                   " failed");
  row2("occloop", config.occloop_version);
  h += "</table>\n<h2>Suite metrics</h2>\n<table>\n<tr><th class=\"l\">metric</th><th>mean</th><th>95% CI</th><th>n</th>"
       "<th>better</th></tr>\n";
  const nlohmann::json metrics = Get(summary, "metrics");
  if (metrics.is_object()) {
    for (auto it = metrics.begin(); it != metrics.end(); ++it) {
      const nlohmann::json& m = it.value();
      h += "<tr><td class=\"l\">" + plot::Escape(it.key()) + "</td><td>" + HtmlNumber(Get(m, "mean")) + "</td><td>[" +
           HtmlNumber(Get(m, "ci_low")) + ", " + HtmlNumber(Get(m, "ci_high")) + "]</td><td>" + HtmlNumber(Get(m, "n")) + "</td><td>" +
           (Get(m, "higher_is_better").is_boolean() && Get(m, "higher_is_better").get<bool>() ? "higher" : "lower") +
           "</td></tr>\n";
    }
  }
  h += "</table>\n";
  h += SuitePlots(summary);
  h += "<h2>Runs</h2>\n<table>\n<tr><th class=\"l\">run</th><th class=\"l\">type</th><th class=\"l\">status</th>";
  for (const MetricDecl* c : metric::kReportRunColumns) h += std::string("<th>") + c->name + "</th>";
  h += "<th class=\"l\">video</th></tr>\n";
  for (const EpisodeResult& r : results) {
    const std::string page_rel = "scenarios/" + r.id.run_id + "/index.html";
    h += std::string("<tr") + (r.ok ? "" : " class=\"failed\"") + "><td class=\"l\"><a href=\"" + plot::Escape(page_rel) +
         "\">" + plot::Escape(r.id.run_id) + "</a></td><td class=\"l\">" + plot::Escape(r.id.scenario_type) + "</td><td class=\"l\">" +
         (r.ok ? std::string("ok") : "failed: " + plot::Escape(r.error)) + "</td>";
    for (const MetricDecl* c : metric::kReportRunColumns) h += "<td>" + HtmlNumber(Get(r.metrics, c->name)) + "</td>";
    const std::string video_rel = "scenarios/" + r.id.run_id + "/video.mp4";
    if (FileExists((std::filesystem::path(out_dir) / video_rel).string())) {
      h += "<td class=\"l\"><a href=\"" + plot::Escape(video_rel) + "\">video.mp4</a></td>";
    } else {
      h += "<td class=\"l\">&ndash;</td>";
    }
    h += "</tr>\n";
  }
  h += "</table>\n</body></html>\n";
  return h;
}

void WriteReportHtml(const std::string& out_dir, const RunConfig& config, const nlohmann::json& summary,
                     const std::vector<EpisodeResult>& results) {
  for (const EpisodeResult& r : results) {
    const std::string run_dir = RunDir(out_dir, r.id.run_id);
    if (std::filesystem::is_directory(run_dir)) WriteScenarioPage(run_dir, config, r);
  }
  WriteFileAtomic((std::filesystem::path(out_dir) / "report.html").string(), ReportHtml(out_dir, config, summary, results));
}

}  // namespace occloop
