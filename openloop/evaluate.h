// The open-loop evaluation loop behind `occloop openloop` and `occloop score`.
//
// For every sample of the split (or the first `limit`): load the ground truth,
// predict (model, oracle or a prediction folder), score, and add to the
// tables in sample order. Workers (threads, each with its own predictor) run
// ahead of the in-order commit by at most 2 x jobs samples, so memory does not
// grow with the number of samples and the tables do not depend on `jobs`.
//
// OUT/ holds:
//   run.json       the effective options (checked on --resume)
//   samples.jsonl  one SampleScore per finished sample, in sample order (the
//                  resume journal; a torn last line is dropped)
//   tables.json    OpenLoopTables::ToJson, tables.md its Markdown
// With `dump_dir`, every prediction is also written in the `occloop score`
// folder format (openloop/predictor.h).
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <map>
#include <string>

#include "openloop/predictor.h"

namespace occloop::openloop {

struct OpenLoopOptions {
  std::string dataroot;
  std::string version;
  std::string occ_dir;       ///< default: DATAROOT/gts
  std::string split = "val";
  std::string model_name;    ///< the name in the tables ("oracle", "preworld:ckpt", "score:DIR")
  std::string out_dir;
  std::string dump_dir;      ///< empty: no dump
  int jobs = 1;
  long limit = 0;            ///< 0: every sample
  bool copy_paste = false;   ///< add the Copy&Paste row to Table 2
  bool constant_velocity = false;  ///< add the constant-velocity rows to Table 3
  bool resume = false;
};

struct OpenLoopProgress {
  size_t done = 0;      ///< committed this run
  size_t total = 0;     ///< to do this run (resumed ones excluded)
  size_t resumed = 0;   ///< taken from the journal
  double elapsed_s = 0.0;
};

struct OpenLoopRunResult {
  nlohmann::json tables;   ///< tables.json
  std::string markdown;    ///< tables.md
  size_t samples = 0;
  size_t resumed = 0;
  /// reason category -> one example message (the first seen), for the summary.
  std::map<std::string, std::string> reason_examples;
};

/// "[########......] 120/6019 samples, 14.2 samples/s, 0:08 elapsed, ETA 6:55".
std::string FormatOpenLoopProgress(const OpenLoopProgress& p, int bar_width = 24);

/// The end-of-run summary: per metric, samples scored and left out by reason,
/// with one example message per reason (file and field).
std::string FormatSkipSummary(const OpenLoopRunResult& result);

/// Runs the evaluation. `progress` is called from the calling thread after
/// each committed sample (may be empty).
/// @throws InputError for bad options or trees (missing table, unknown split,
///   --resume against a different run, an existing run without --resume).
OpenLoopRunResult RunOpenLoop(const OpenLoopOptions& options, const PredictorFactory& predictors,
                              const std::function<void(const OpenLoopProgress&)>& progress);

}  // namespace occloop::openloop
