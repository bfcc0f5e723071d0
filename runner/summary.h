// The suite summary of a batch: summary.json, summary.csv and the table
// printed at the end. Built only from result.json contents, in suite order,
// so its bytes do not depend on -j, scheduling, timing or the host.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "runner/results.h"

namespace occloop {

/// summary.json: metrics/aggregate.h's BuildSuiteSummary (schema
/// "occloop.summary/1": run counts, failed runs with their errors, mean and
/// 95 % bootstrap CI per metric overall and per scenario type, one row per
/// run) plus "suite" and "planner". `results` in suite order.
nlohmann::json BuildSummary(const std::string& suite_name, const std::string& planner,
                            const std::vector<EpisodeResult>& results);

/// summary.csv: metrics/aggregate.h's SuiteSummaryCsv (a header and one row per run).
std::string SummaryCsv(const std::vector<EpisodeResult>& results);

/// A plain-text table for the terminal: one line per run, then SuiteSummaryTable.
std::string SummaryTable(const nlohmann::json& summary);

/// Writes summary.json and summary.csv into out_dir atomically and returns the summary.
nlohmann::json WriteSummaryFiles(const std::string& out_dir, const std::string& suite_name,
                                 const std::string& planner, const std::vector<EpisodeResult>& results);

}  // namespace occloop
