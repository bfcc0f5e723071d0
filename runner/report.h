// report.html of a batch (docs/architecture.md "Outputs"): one static page, no scripts,
// no timestamps (the same results give the same bytes): the batch's suite,
// planner, perception and model; the suite metrics (mean and 95 % CI, n);
// suite plots (each metric's per-run values and CI, overall and per scenario
// type; plot/svg.h); one row per run (status, error, key metrics, occupancy
// scores) linking its scenario page (runner/scenario_page.h) and its
// video.mp4 when the run folder has one.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "runner/results.h"

namespace occloop {

/// The page's HTML. `summary` as BuildSummary returns it; `results` in suite
/// order; `out_dir` is where the page goes (video links are relative to it).
std::string ReportHtml(const std::string& out_dir, const RunConfig& config, const nlohmann::json& summary,
                       const std::vector<EpisodeResult>& results);

/// A metric value as the pages print it: "yes"/"no" for booleans, integers as
/// they are, other numbers with `precision` decimals, "&ndash;" for null or
/// non-finite values.
std::string HtmlNumber(const nlohmann::json& v, int precision = 3);

/// Writes <out_dir>/report.html and each run folder's index.html atomically.
void WriteReportHtml(const std::string& out_dir, const RunConfig& config, const nlohmann::json& summary,
                     const std::vector<EpisodeResult>& results);

}  // namespace occloop
