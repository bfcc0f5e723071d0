#include "runner/scenario_page.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/io.h"
#include "metrics/metric_catalog.h"
#include "planner/fallback_planner.h"
#include "plot/svg.h"
#include "runner/report.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using plot::Escape;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A column of timeline.json (null -> NaN); empty when absent.
std::vector<double> Column(const nlohmann::json& tl, const char* key) {
  std::vector<double> v;
  if (!tl.is_object() || !tl.contains(key) || !tl[key].is_array()) return v;
  for (const auto& x : tl[key]) v.push_back(x.is_number() ? x.get<double>() : kNaN);
  return v;
}

void Points(const nlohmann::json& tl, const char* key, std::vector<double>* x, std::vector<double>* y) {
  if (!tl.is_object() || !tl.contains(key) || !tl[key].is_array()) return;
  for (const auto& p : tl[key]) {
    x->push_back(p.at(0).is_number() ? p.at(0).get<double>() : kNaN);
    y->push_back(p.at(1).is_number() ? p.at(1).get<double>() : kNaN);
  }
}

// One decision line of steps.jsonl, as the page uses it.
struct DecisionLine {
  double t_s = 0.0;
  double x = 0.0, y = 0.0, yaw = 0.0;
  std::vector<std::pair<double, double>> chosen_E;
  bool accepted = true, emergency_stop = false;
  std::string reject_reason, fallback_status;
};

std::vector<DecisionLine> ReadDecisions(const std::string& path) {
  std::vector<DecisionLine> out;
  if (!FileExists(path)) return out;
  std::istringstream in(ReadFileToString(path));
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) throw InputError(path, "line " + std::to_string(n), "a JSON object per line");
    if (!j.contains("decision") || !j["decision"].is_object()) continue;  // an expert run's line
    const nlohmann::json& d = j["decision"];
    DecisionLine dl;
    dl.t_s = j.value("t_s", 0.0);
    const nlohmann::json& ego = j.value("ego", nlohmann::json::object());
    dl.x = ego.value("x", 0.0);
    dl.y = ego.value("y", 0.0);
    dl.yaw = ego.value("yaw", 0.0);
    for (const auto& p : d.value("chosen", nlohmann::json::array())) dl.chosen_E.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    dl.accepted = d.value("gate_accepted", true);
    dl.emergency_stop = d.value("emergency_stop", false);
    dl.reject_reason = d.value("reject_reason", std::string());
    dl.fallback_status = d.value("fallback_status", std::string());
    out.push_back(std::move(dl));
  }
  return out;
}

std::string Row(const std::string& k, const std::string& v_html) {
  return "<tr><th class=\"l\">" + Escape(k) + "</th><td class=\"l\">" + v_html + "</td></tr>\n";
}

std::string IdentityTable(const RunConfig& config, const EpisodeResult& r) {
  std::string h = "<table>\n";
  h += Row("scenario", Escape(r.id.scenario) + " (" + Escape(r.id.scenario_type) + "), seed " + std::to_string(r.id.seed));
  h += Row("planner", Escape(r.id.planner.empty() ? config.planner : r.id.planner));
  h += Row("perception", Escape(r.id.perception));
  h += Row("model", Escape(r.id.model.empty() ? "none" : ModelSpecLabel(r.id.model)));
  h += Row("status", r.ok ? "ok" : "<b>failed</b>: " + Escape(r.error));
  return h + "</table>\n";
}

std::string MetricsTable(const nlohmann::json& m) {
  std::string h = "<table>\n<tr><th class=\"l\">metric</th><th>value</th></tr>\n";
  for (const MetricDecl* d : metric::kScenarioKeyMetrics) {
    const char* k = d->name;
    if (!m.contains(k)) continue;
    h += "<tr><td class=\"l\">" + std::string(k) + "</td><td>" + HtmlNumber(m[k]) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

// Collisions as red markers, emergency stops as orange ones.
std::vector<plot::Marker> TimeMarkers(const nlohmann::json& m, const std::vector<DecisionLine>& decisions) {
  std::vector<plot::Marker> out;
  for (const auto& c : m.value("collisions", nlohmann::json::array())) {
    out.push_back({c.value("t_s", 0.0), 0.0, "#d62728",
                   "collision with " + c.value("other_id", std::string()) + " (" + c.value("kind", std::string()) + ")"});
  }
  for (const DecisionLine& d : decisions) {
    if (d.emergency_stop) out.push_back({d.t_s, 0.0, "#ff7f0e", "emergency stop"});
  }
  return out;
}

std::string BevSection(const nlohmann::json& tl, const std::vector<DecisionLine>& decisions, const nlohmann::json& m) {
  std::vector<plot::Series> paths;
  plot::Series route("route");
  route.color = "#bbbbbb";
  route.width_px = 5;
  Points(tl, "route_W", &route.x, &route.y);
  plot::Series expert("expert's path");
  expert.color = "#2ca02c";
  expert.dashed = true;
  Points(tl, "expert_W", &expert.x, &expert.y);
  plot::Series driven("executed path");
  driven.color = "#1f77b4";
  driven.width_px = 2;
  driven.x = Column(tl, "x_m");
  driven.y = Column(tl, "y_m");
  // The planned trajectory of every decision, in the world frame (NaN breaks
  // the line between decisions).
  plot::Series planned("planned trajectory (each decision)");
  planned.color = "#ff7f0e";
  planned.width_px = 1;
  for (const DecisionLine& d : decisions) {
    const double c = std::cos(d.yaw), s = std::sin(d.yaw);
    planned.x.push_back(d.x);
    planned.y.push_back(d.y);
    for (const auto& [px, py] : d.chosen_E) {
      planned.x.push_back(d.x + c * px - s * py);
      planned.y.push_back(d.y + s * px + c * py);
    }
    planned.x.push_back(kNaN);
    planned.y.push_back(kNaN);
  }
  paths = {route, expert, planned, driven};
  std::vector<plot::Marker> points;
  const std::vector<double> t = Column(tl, "t_s");
  for (const auto& col : m.value("collisions", nlohmann::json::array())) {
    // The ego's position at the collision's step.
    const double tc = col.value("t_s", 0.0);
    for (size_t k = 0; k < t.size() && k < driven.x.size(); ++k) {
      if (std::abs(t[k] - tc) < 1e-6) {
        points.push_back({driven.x[k], driven.y[k], "#d62728", "collision at " + HtmlNumber(tc, 1) + " s"});
        break;
      }
    }
  }
  // Framed on what was driven, planned and expected (the route may run far beyond).
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const plot::Series* se : {&expert, &planned, &driven}) {
    for (size_t i = 0; i < se->x.size() && i < se->y.size(); ++i) {
      if (!std::isfinite(se->x[i]) || !std::isfinite(se->y[i])) continue;
      x0 = std::min(x0, se->x[i]); x1 = std::max(x1, se->x[i]);
      y0 = std::min(y0, se->y[i]); y1 = std::max(y1, se->y[i]);
    }
  }
  plot::PlotFrame f;
  f.title = "Bird's-eye view (world frame, m)";
  f.width_px = 900;
  if (x0 <= x1) {
    constexpr double kMargin_m = 15.0;
    f.x_min = x0 - kMargin_m; f.x_max = x1 + kMargin_m;
    f.y_min = y0 - kMargin_m; f.y_max = y1 + kMargin_m;
  }
  std::string h = "<h2>Route and paths</h2>\n" + plot::BevPlot(f, paths, points) + "\n";
  return h + plot::LegendHtml(paths) + "\n";
}

std::string TimeSeriesSection(const nlohmann::json& tl, const std::vector<plot::Marker>& markers) {
  const std::vector<double> t = Column(tl, "t_s");
  struct Spec {
    const char* key;
    const char* title;
    const char* unit;
  };
  const Spec specs[] = {{"speed_mps", "Speed", "m/s"},
                        {"accel_mps2", "Acceleration (smoothed, as the comfort metric)", "m/s\xc2\xb2"},
                        {"ttc_s", "Time to collision (gaps: none on a collision course)", "s"},
                        {"nearest_agent_m", "Gap to the nearest agent", "m"}};
  std::string h = "<h2>Over time</h2>\n<p>Red lines: collisions; orange: emergency stops.</p>\n";
  for (const Spec& s : specs) {
    plot::Series se(s.title);
    se.x = t;
    se.y = Column(tl, s.key);
    plot::PlotFrame f;
    f.title = s.title;
    f.x_label = "t (s)";
    f.y_label = s.unit;
    f.width_px = 900;
    f.x_min = t.empty() ? 0.0 : t.front();
    f.x_max = t.empty() ? 1.0 : t.back();
    if (std::string(s.key) == "ttc_s" || std::string(s.key) == "nearest_agent_m") f.y_min = 0.0;
    h += plot::LinePlot(f, {se}, markers) + "\n";
  }
  return h;
}

std::string GateSection(const std::vector<DecisionLine>& decisions, const nlohmann::json& tl) {
  if (decisions.empty()) return "<h2>Safety gate</h2>\n<p>No decisions (the expert drives).</p>\n";
  plot::EventRow accepted("accepted"), fb_ok("fallback succeeded"), fb_fail("fallback failed"), stop("emergency stop");
  std::map<std::string, plot::EventRow> rejected;
  for (const DecisionLine& d : decisions) {
    const std::string at = HtmlNumber(d.t_s, 1) + " s";
    if (d.accepted) {
      accepted.events.push_back({d.t_s, 0, "#2ca02c", at});
      continue;
    }
    const std::string reason = d.reject_reason.empty() ? "unspecified" : d.reject_reason;
    plot::EventRow& row = rejected[reason];
    row.label = "rejected: " + reason;
    row.events.push_back({d.t_s, 0, "#d62728", at});
    const bool ok = IsFallbackSuccessName(d.fallback_status);
    (ok ? fb_ok : fb_fail).events.push_back({d.t_s, 0, ok ? "#1f77b4" : "#7f7f7f", at + ": " + d.fallback_status});
    if (d.emergency_stop) stop.events.push_back({d.t_s, 0, "#ff7f0e", at});
  }
  std::vector<plot::EventRow> rows = {accepted};
  for (auto& [reason, row] : rejected) rows.push_back(row);
  rows.push_back(fb_ok);
  rows.push_back(fb_fail);
  rows.push_back(stop);
  const std::vector<double> t = Column(tl, "t_s");
  plot::PlotFrame f;
  f.title = "Decisions of the safety gate";
  f.x_label = "t (s)";
  f.width_px = 900;
  f.x_min = t.empty() ? decisions.front().t_s : t.front();
  f.x_max = t.empty() ? decisions.back().t_s : t.back();
  return "<h2>Safety gate</h2>\n" + plot::EventStripPlot(f, rows) + "\n";
}

// Off-road spans from the per-step flags.
std::vector<std::pair<double, double>> OffroadSpans(const nlohmann::json& tl) {
  std::vector<std::pair<double, double>> spans;
  const std::vector<double> t = Column(tl, "t_s");
  const std::vector<double> off = Column(tl, "offroad");
  for (size_t k = 0; k < off.size() && k < t.size(); ++k) {
    if (off[k] != 1.0) continue;
    if (!spans.empty() && k > 0 && off[k - 1] == 1.0) spans.back().second = t[k];
    else spans.emplace_back(t[k], t[k]);
  }
  return spans;
}

std::string EventsSection(const nlohmann::json& m, const nlohmann::json& tl) {
  std::string h = "<h2>Collisions and infractions</h2>\n";
  const nlohmann::json collisions = m.value("collisions", nlohmann::json::array());
  h += "<table>\n<tr><th>t (s)</th><th class=\"l\">event</th><th class=\"l\">other</th><th class=\"l\">kind</th>"
       "<th class=\"l\">at fault</th><th>ego speed (m/s)</th></tr>\n";
  int rows = 0;
  for (const auto& c : collisions) {
    h += "<tr><td>" + HtmlNumber(c.value("t_s", 0.0), 1) + "</td><td class=\"l\">collision</td><td class=\"l\">" +
         Escape(c.value("other_id", std::string())) + " (" + Escape(c.value("other_class", std::string())) +
         ")</td><td class=\"l\">" + Escape(c.value("kind", std::string())) + "</td><td class=\"l\">" +
         (c.value("at_fault", false) ? "yes" : "no") + "</td><td>" + HtmlNumber(c.value("ego_speed_mps", 0.0), 1) + "</td></tr>\n";
    ++rows;
  }
  for (double t : Column(tl, "red_light_t_s")) {
    h += "<tr><td>" + HtmlNumber(t, 1) + "</td><td class=\"l\">red-light violation</td><td></td><td></td><td class=\"l\">yes</td><td></td></tr>\n";
    ++rows;
  }
  for (const auto& [a, b] : OffroadSpans(tl)) {
    h += "<tr><td>" + HtmlNumber(a, 1) + "</td><td class=\"l\">off the drivable area until " + HtmlNumber(b, 1) +
         " s</td><td></td><td></td><td></td><td></td></tr>\n";
    ++rows;
  }
  if (rows == 0) h += "<tr><td colspan=\"6\" class=\"l\">none</td></tr>\n";
  return h + "</table>\n";
}

}  // namespace

std::string ScenarioPageHtml(const std::string& run_dir, const RunConfig& config, const EpisodeResult& r) {
  const std::string tl_path = (fs::path(run_dir) / "timeline.json").string();
  const nlohmann::json tl = FileExists(tl_path) ? ReadJsonFile(tl_path) : nlohmann::json::object();
  const std::vector<DecisionLine> decisions = ReadDecisions((fs::path(run_dir) / "steps.jsonl").string());
  const nlohmann::json m = r.metrics.is_object() ? r.metrics : nlohmann::json::object();
  std::string h = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>occloop: " + Escape(r.id.run_id) +
                  "</title>\n<style>body{font-family:sans-serif;margin:1.5em;max-width:960px}"
                  "table{border-collapse:collapse;margin-bottom:1.2em}td,th{border:1px solid #bbb;padding:2px 6px;"
                  "text-align:right}th{background:#eee}td.l,th.l{text-align:left}svg.plot{display:block;margin:0.6em 0}"
                  ".legend span{margin-right:1.2em}video{max-width:100%}</style></head><body>\n";
  h += "<p><a href=\"../../report.html\">&larr; suite report</a></p>\n<h1>" + Escape(r.id.run_id) + "</h1>\n";
  h += IdentityTable(config, r);
  if (FileExists((fs::path(run_dir) / "video.mp4").string())) {
    h += "<h2>Video</h2>\n<video id=\"video\" controls preload=\"metadata\" src=\"video.mp4\"></video>\n";
  }
  if (r.ok) h += "<h2>Metrics</h2>\n" + MetricsTable(m);
  if (!tl.empty()) {
    const std::vector<plot::Marker> markers = TimeMarkers(m, decisions);
    h += BevSection(tl, decisions, m);
    h += TimeSeriesSection(tl, markers);
  }
  if (r.ok) h += GateSection(decisions, tl) + EventsSection(m, tl);
  return h + "</body></html>\n";
}

void WriteScenarioPage(const std::string& run_dir, const RunConfig& config, const EpisodeResult& result) {
  WriteFileAtomic((fs::path(run_dir) / "index.html").string(), ScenarioPageHtml(run_dir, config, result));
}

}  // namespace occloop
