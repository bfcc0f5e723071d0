// scenarios/<run>/index.html: the page of one run, linked from report.html
// (docs/architecture.md "Outputs"). Static HTML with inline SVG
// (plot/svg.h): no scripts, no network, no timings, so the same run gives
// the same bytes.
//
// What it shows, from the run folder's files:
//   result.json    identity, status, key metrics, collisions (time, party,
//                  kind, fault), gate rejection reasons;
//   timeline.json  (EpisodeTimeline) the route, the expert's and the executed
//                  path; speed, smoothed acceleration, TTC and the gap to the
//                  nearest agent over time; off-road spans; red-light times;
//   steps.jsonl    per decision: the planned (chosen) trajectory, drawn on the
//                  bird's-eye plot in the world frame, and the gate's verdict:
//                  accepted, rejected (with its reason), the fallback's result,
//                  emergency stops, on one timeline;
//   video.mp4      embedded with <video> when present.
// A run without timeline.json (a failed run, or one written before it existed)
// gets the tables and whatever the other files allow.
#pragma once

#include <string>

#include "runner/results.h"

namespace occloop {

/// The page's HTML for the run in `run_dir`. @throws InputError naming the file
/// when timeline.json or a line of steps.jsonl is not valid JSON.
std::string ScenarioPageHtml(const std::string& run_dir, const RunConfig& config, const EpisodeResult& result);

/// Writes <run_dir>/index.html atomically.
void WriteScenarioPage(const std::string& run_dir, const RunConfig& config, const EpisodeResult& result);

}  // namespace occloop
