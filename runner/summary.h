// The suite summary of a batch: summary.json, summary.csv and the table
// printed at the end. Built only from result.json contents, in suite order,
// so its bytes do not depend on -j, scheduling, timing or the host.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "runner/results.h"

namespace occloop {

/// summary.json: suite, planner, run counts, the failed runs with their
/// errors, the aggregate over the runs that finished (mean and 95 % CI per
/// metric, overall and per scenario type) and one row per run.
/// `results` must be sorted by RunIdentity::index.
nlohmann::json BuildSummary(const std::string& suite_name, const std::string& planner,
                            const std::vector<EpisodeResult>& results);

/// summary.csv: a header and one row per run (suite order).
std::string SummaryCsv(const std::vector<EpisodeResult>& results);

/// A plain-text table for the terminal: one line per run, then the aggregate.
std::string SummaryTable(const nlohmann::json& summary);

/// Writes summary.json and summary.csv into out_dir atomically and returns the summary.
nlohmann::json WriteSummaryFiles(const std::string& out_dir, const std::string& suite_name,
                                 const std::string& planner, const std::vector<EpisodeResult>& results);

}  // namespace occloop
