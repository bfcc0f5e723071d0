// What one scenario run leaves on disk, and how it is read back.
//
// Layout of a run folder (docs/architecture.md "Outputs"):
//   <out>/run.yaml                          effective configuration (RunConfig)
//   <out>/scenarios/<name>-s<seed>/result.json   EpisodeResult (deterministic bytes)
//                                  timing.json   wall-clock figures (not deterministic)
//                                  steps.jsonl   one line per decision
//                                  expert_log.json  (expert runs) ego pose every 0.1 s
//   <out>/summary.json, summary.csv         suite summary (runner/summary.h)
//   <out>/logs/worker-<k>.log               worker stderr (batch runs)
//
// result.json holds nothing that depends on wall-clock time, scheduling,
// the host or absolute paths: the same scenario, seed and planner give the
// same bytes whatever -j is.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "planner/planner_config.h"
#include "scenarios/scenario.h"

namespace occloop {

/// Which run this is: one suite entry (scenario + seed) and a planner.
struct RunIdentity {
  int index = -1;               ///< position in the suite (-1 for a lone `occloop episode`)
  std::string run_id;           ///< "<scenario name>-s<seed>", the folder name
  std::string scenario;         ///< scenario name
  std::string scenario_type;    ///< situation tag ("car_following", ...)
  std::string scenario_file;    ///< path to the scenario YAML (only its file name goes to result.json)
  uint64_t seed = 0;
  std::string planner;          ///< "expert", a MakePlanner name, "model" or "model+gate"
  std::string perception = "oracle";  ///< runner/loop_options.h
  std::string model;            ///< the --model spec; "" without a model

  static RunIdentity FromEntry(const SuiteEntry& entry, int index, const std::string& planner);
};

/// The outcome of one run. status "ok" or "failed"; a failed run carries a
/// one-line error and no metrics.
struct EpisodeResult {
  RunIdentity id;
  bool ok = false;
  std::string error;                       ///< one line; empty when ok
  nlohmann::json metrics;                  ///< ClosedLoopMetrics::ToJson(); null when failed
  std::vector<std::string> sim_warnings;   ///< SUMO warnings the episode raised
  /// The failure was bad input (an InputError: a scenario, network or model
  /// file): `occloop episode` exits 2 for it, 1 for other failures. Not in
  /// result.json.
  bool bad_input = false;

  nlohmann::json ToJson() const;
  /// @throws InputError naming `file` when a key is missing or mistyped.
  static EpisodeResult FromJson(const nlohmann::json& j, const std::string& file);
};

/// A --model spec with every path reduced to its file name
/// ("copy-paste:preworld:/x/small.ckpt" -> "copy-paste:preworld:small.ckpt"):
/// what result.json records, so that results do not depend on where files live.
std::string ModelSpecLabel(const std::string& spec);

/// A failed result for `id` with `error` collapsed to one line.
EpisodeResult FailedResult(const RunIdentity& id, const std::string& error);

/// Collapses newlines and runs of whitespace to single spaces and trims.
std::string OneLine(const std::string& text);

/// <out_dir>/scenarios/<run_id>
std::string RunDir(const std::string& out_dir, const std::string& run_id);
/// <run_dir>/result.json
std::string ResultPath(const std::string& run_dir);

/// Writes <run_dir>/result.json atomically (write, fsync, rename).
/// @throws std::runtime_error on an IO failure.
void WriteResult(const std::string& run_dir, const EpisodeResult& result);
/// Reads <run_dir>/result.json; std::nullopt when it does not exist.
/// @throws InputError naming the file when it is malformed.
std::optional<EpisodeResult> ReadResult(const std::string& run_dir);

/// The effective configuration of a batch, written as <out>/run.yaml.
struct RunConfig {
  std::string occloop_version;
  std::string suite_file;
  std::string suite_name;
  int suite_entries = 0;          ///< entries in the whole suite (all shards)
  std::string planner;
  std::string perception = "oracle";
  std::string model;              ///< --model spec ("" without)
  int render_width = 0;           ///< camera images per view (0: no rendering)
  int render_height = 0;
  int model_threads = 1;
  bool video = false;
  int jobs = 1;
  int shard_index = 0;
  int shard_count = 1;
  bool resume = false;
  std::string cache_dir;
  /// The effective gate, fallback and tracker settings, every field
  /// (`planner_config:`; a run.yaml without the section reads as the defaults).
  PlannerConfig planner_config;
  struct Run {
    int index = 0;
    std::string run_id;
    std::string scenario_file;
    uint64_t seed = 0;
  };
  std::vector<Run> runs;          ///< the runs this batch covers, in suite order
  std::vector<std::string> merged_from;  ///< `occloop merge`: the source folders
};

/// Writes <out_dir>/run.yaml atomically.
void WriteRunConfig(const std::string& out_dir, const RunConfig& config);
/// Reads <out_dir>/run.yaml; std::nullopt when absent.
/// @throws InputError naming the file, key and expected type when malformed.
std::optional<RunConfig> ReadRunConfig(const std::string& out_dir);

}  // namespace occloop
