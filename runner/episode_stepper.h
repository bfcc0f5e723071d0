// One closed-loop episode driven one decision at a time from outside (the
// Python `occloop.Env`, python/README.md): the caller sees what a world model
// would see and hands in the trajectory a model would have proposed.
//
// The proposal plays the model's part of the "model+gate" planner (or the raw
// "model" planner with gate = false): the same safety gate, OMPL fallback,
// emergency stop, tracker, simulator and metrics as a C++ run, through the
// same EpisodeLoop (runner/episode_loop.h) that RunEpisode drives. No proposal
// (std::nullopt) is a model failure: rejected as "nan" (gate) or an emergency
// stop (raw). Finish writes the run folder as `occloop episode` does:
// result.json, steps.jsonl, timing.json, timeline.json (and video.mp4).
//
//   EpisodeStepper env(options);                 // t = 0, first decision observed
//   while (!env.done()) {
//     model::Observation obs = env.Observation();
//     StepOutcome o = env.Step(MyPlanner(obs));  // the sim runs to the next decision
//   }
//   env.Finish();
#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/trajectory.h"
#include "core/world_state.h"
#include "metrics/closed_loop.h"
#include "model/world_model.h"
#include "planner/planner_config.h"
#include "runner/episode.h"
#include "runner/loop_options.h"

namespace occloop {

class EpisodeLoop;
struct PreparedEpisode;

/// What one Step did.
struct StepOutcome {
  /// The decision's steps.jsonl line: t_s, ego, decision (candidate, chosen,
  /// gate_accepted, reject_reason, fallback_status, emergency_stop), gate
  /// (source, first_failure_s, fallback_detail; gated runs).
  nlohmann::json decision;
  /// Per-decision terms, from the metrics before and after the step:
  /// progress_m, distance_m, route_completion (increments), collisions,
  /// at_fault_collisions, offroad_events, red_light_violations (new ones),
  /// offroad_time_s (increment); gate_rejected, emergency_stop, fallback_used
  /// (this decision).
  nlohmann::json reward;
  /// ClosedLoopMetrics::ToJson of the episode so far (the expert's log as reference).
  nlohmann::json metrics;
  bool done = false;  ///< the simulator finished: no decision is left
};

struct StepperOptions {
  std::string scenario_file;
  std::optional<uint64_t> seed;      ///< none: the scenario's
  std::string run_dir;               ///< Finish writes the run's files here
  std::string cache_dir;             ///< "" = DefaultCacheDir(run_dir) (runner/batch.h), as `occloop episode`
  bool gate = true;                  ///< "model+gate"; false: "model" (raw)
  std::string perception = kOraclePerception;  ///< what the gate sees: "oracle" or "oracle-occupancy"
  int render_width = kDefaultRenderWidth, render_height = kDefaultRenderHeight;
  int threads = 1;                   ///< voxeliser threads (LoopOptions::model_threads)
  bool video = false;                ///< video.mp4 in run_dir
  PlannerConfig planner_config;      ///< gate, fallback, tracker
  int history_frames = 0;            ///< history keyframes in Observation()
  std::string model_label = "external";  ///< result.json's "model"
};

class EpisodeStepper {
 public:
  /// Materialises the scenario, obtains the expert log (cache or a run now),
  /// starts the simulation and observes the first decision.
  /// @throws InputError (scenario), std::invalid_argument (options), SimError.
  explicit EpisodeStepper(const StepperOptions& options);
  ~EpisodeStepper();
  EpisodeStepper(const EpisodeStepper&) = delete;
  EpisodeStepper& operator=(const EpisodeStepper&) = delete;

  bool done() const;
  const RunIdentity& id() const { return id_; }
  /// The world at the current decision (or at the end).
  const WorldState& state() const;
  /// What a model sees at the current decision: the six views at the render
  /// size (frames[0]; history_frames more, newest first), rig, ego state, command.
  /// @throws std::logic_error when done.
  model::Observation Observation() const;
  /// Decides with `proposal` as the model's trajectory (ego frame, 0.5 s
  /// waypoints) and runs the simulator to the next decision.
  /// @throws std::logic_error when done or finished; whatever the loop throws
  ///   (then Finish writes a failed result).
  StepOutcome Step(const std::optional<Trajectory>& proposal);
  /// Writes the run folder (before done: the metrics of what was driven). Once.
  /// @throws std::logic_error the second time; std::runtime_error when result.json cannot be written.
  EpisodeResult Finish();
  bool finished() const { return finished_; }

 private:
  EpisodeOptions options_;
  RunIdentity id_;
  EpisodeTiming timing_;
  std::chrono::steady_clock::time_point t0_;
  std::unique_ptr<PreparedEpisode> run_;
  std::unique_ptr<EpisodeLoop> loop_;
  ClosedLoopMetrics last_metrics_;
  std::optional<EpisodeResult> failed_;
  bool finished_ = false;
};

}  // namespace occloop
