// Batch runs of a suite over worker processes (docs/architecture.md "Process model and
// scale"), sharding, resume, and merging shard results.
//
// RunBatch starts N workers (`<worker_exe> worker ...`, runner/worker.h) with
// pipes on stdin/stdout and stderr appended to <out>/logs/worker-<k>.log, and
// hands out the suite entries of the shard one at a time. A worker that dies
// (signal, non-zero exit, early exit) is replaced; the run it held is
// recorded as failed (result.json with the reason) unless it had already
// written its result. With episode_timeout_s, a worker stuck on one run is
// killed and that run recorded as failed the same way. Workers die with the
// parent (PR_SET_PDEATHSIG).
//
// Files: run.yaml, scenarios/<run>/..., summary.json, summary.csv (only
// result.json contents: byte-identical for any -j) and timing.json (wall
// clock; not deterministic).
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "runner/loop_options.h"
#include "runner/progress.h"

namespace occloop {

/// `--shard i/N`: the entries with index % N == i.
struct Shard {
  int index = 0;
  int count = 1;
  /// Parses "i/N" with 0 <= i < N. @throws std::invalid_argument naming the text and what was expected.
  static Shard Parse(const std::string& text);
  bool Contains(size_t entry_index) const { return static_cast<int>(entry_index % static_cast<size_t>(count)) == index; }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};

/// What a batch reports while it runs (for a progress bar).
struct BatchEvent {
  ProgressState progress;
  bool run_finished = false;  ///< false: a periodic refresh
  std::string run_id;
  bool ok = false;
  std::string error;
  double run_wall_s = 0.0;
};

struct BatchOptions {
  std::string suite_file;
  std::string planner = "expert";
  /// Perception, model, render size, model threads, video (loop.planner is
  /// ignored: `planner` names it). The render size is fixed here (from the
  /// model when 0) and handed to every worker; each worker loads the model once.
  LoopOptions loop;
  int jobs = 1;
  std::string out_dir;
  std::string cache_dir;           ///< empty: DefaultCacheDir(out_dir)
  bool resume = false;             ///< skip runs whose result.json has status ok
  Shard shard;
  std::string worker_exe;          ///< the occloop binary; empty: /proc/self/exe
  std::string log_level = "info";  ///< passed to the workers
  /// A worker still on one run this long after it started it is killed and
  /// the run recorded as failed ("exceeded the episode timeout"); a worker
  /// that never starts the run gets 120 s more (start-up). 0 = no limit.
  double episode_timeout_s = 0.0;
  std::function<void(const BatchEvent&)> on_event;  ///< optional
};

struct BatchReport {
  size_t selected = 0;     ///< entries in the shard
  size_t skipped = 0;      ///< already complete (--resume)
  size_t executed = 0;
  size_t ok = 0;           ///< over all selected runs
  size_t failed = 0;
  size_t worker_crashes = 0;
  double wall_s = 0.0;
  double simulated_s = 0.0;  ///< episode seconds of the executed runs that finished ok
  nlohmann::json summary;
};

/// <out_dir>/../.cache (shared by the runs beside it).
std::string DefaultCacheDir(const std::string& out_dir);

/// Runs the shard of the suite. Writes run.yaml first, summary files and
/// report.html (runner/report.h) last.
/// @throws InputError for a bad suite, or when --resume meets a run.yaml of
///   another planner, suite or shard; std::invalid_argument for an unknown
///   planner or jobs < 1; std::runtime_error when workers cannot be started.
BatchReport RunBatch(const BatchOptions& options);

struct MergeReport {
  size_t runs = 0;
  size_t ok = 0;
  size_t failed = 0;
  std::vector<int> missing;   ///< suite indices no source covers
  nlohmann::json summary;
};

/// Joins the run folders of shards (same suite and planner) into out_dir:
/// copies each scenarios/<run>/ folder (unless out_dir is that source) and
/// writes run.yaml, summary.json and summary.csv. The summary of merged
/// shards is byte-identical to the summary of the unsharded batch.
/// @throws InputError when a source has no run.yaml, sources disagree on
///   suite or planner, or two sources hold different results for one run.
MergeReport MergeRuns(const std::vector<std::string>& source_dirs, const std::string& out_dir);

}  // namespace occloop
