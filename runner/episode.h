// One closed-loop episode (docs/architecture.md "The loop"): a scenario with a seed,
// driven by the expert (SUMO) or by a Planner through the tracker.
//
//   every 0.1 s step:   Tracker::Step -> TrafficSim::StepWithEgo -> ClosedLoopRecorder::AddStep
//   every 0.5 s (every kStepsPerKeyframe steps, from t = 0): a decision
//                       [sensors: RenderScene::Update, six views at the model's
//                        input size, voxelised GT with mask_camera]
//                       [model: Observation (current + k history keyframes) ->
//                        WorldModel::Predict, once; its occupancy scored online]
//                       Perception (oracle | oracle-occupancy | model) -> Planner::Plan
//                       -> Tracker::SetTrajectory (a non-finite trajectory from
//                       an ungated planner is rejected: emergency stop)
//                       [video: one frame]
//   until TrafficSim::Finished().
//
// With a model: a model error (any non-ok Status) or NaN waypoints become a
// rejected decision (reason "nan"), then the gate's fallback / emergency stop
// for "model+gate" or an emergency stop for the ungated "model"; never a
// crash. Model latency and render latency go to steps.jsonl and timing.json
// only; occupancy scores (decision_sensors.h OccupancyScorer) and
// model_failures go into result.json metrics.
//
// An expert run lets SUMO drive and saves the ego log (pose every 0.1 s) as
// expert_log.json; it is the reference for log divergence and progress of
// every other planner on the same scenario and seed. A non-expert run takes
// the expert log from the expert cache (<cache>/expert/), or runs the expert
// first in this process (libsumo allows sequential simulations) and caches
// it atomically.
//
// The loop itself is runner/episode_loop.h EpisodeLoop (one decision per
// Observe + Decide); RunEpisode drives it to the end, EpisodeStepper
// (runner/episode_stepper.h) one decision at a time with the proposal from outside.
#pragma once

#include <cstdint>
#include <string>

#include "metrics/closed_loop.h"
#include "runner/loop_options.h"
#include "runner/results.h"
#include "scenarios/scenario.h"

namespace occloop {

/// The planner name that means "SUMO drives the ego".
inline constexpr const char* kExpertPlanner = "expert";

/// Camera size when rendering without a model (a video of an oracle run).
inline constexpr int kDefaultRenderWidth = 320;
inline constexpr int kDefaultRenderHeight = 180;

/// Every planner name `--planner` accepts: "expert" followed by PlannerNames().
std::vector<std::string> RunnablePlanners();
/// @throws std::invalid_argument for an unknown name (message lists the known ones).
void ValidatePlannerName(const std::string& planner);

namespace model {
class WorldModel;
}

struct EpisodeOptions {
  RunIdentity id;          ///< scenario file, seed, planner, names; perception and model are taken from `loop`
  std::string run_dir;     ///< result.json, steps.jsonl, timing.json go here
  std::string cache_dir;   ///< MaterialiseScenario outputs and the expert cache
  /// Perception, model spec, render size, threads, video. loop.planner is
  /// ignored (id.planner names the planner); Resolve() is called on a copy.
  LoopOptions loop;
  /// The loaded model (borrowed; a worker loads it once for all its runs).
  /// Null with loop.model_spec set: RunEpisode loads it for this run.
  model::WorldModel* model = nullptr;
  /// Log a failed run as a warning (batches); `occloop episode` reports it itself.
  bool log_failure = true;
};

/// Wall-clock figures of one run (timing.json; never in result.json).
struct EpisodeTiming {
  double wall_s = 0.0;           ///< whole run, including an expert pre-run
  double expert_wall_s = 0.0;    ///< the expert pre-run (0 when cached or expert run)
  bool expert_log_cached = false;
  long steps = 0;
  double simulated_s = 0.0;      ///< episode time simulated by the run itself
  int decisions = 0;
  double planning_ms_mean = 0.0;
  double planning_ms_max = 0.0;
  /// Per-decision means and maxima (ms) of the parts, over the decisions
  /// where the part ran: render (six views), voxelise (GT + masks, and the
  /// oracle forecast), model (Predict), gate (the check of the candidate),
  /// fallback (OMPL search, decisions where it ran), score (the online
  /// occupancy scores, decisions with a model), sim (one 0.1 s step of the
  /// tracker and SUMO, per step of a planner-driven run). model_load_ms:
  /// loading inside this run (0 when the worker had it loaded).
  struct Part {
    int n = 0;
    double sum_ms = 0.0, max_ms = 0.0;
    void Add(double ms);
    nlohmann::json ToJson() const;
  };
  Part render, voxelise, model, gate, fallback, score, sim;
  double model_load_ms = 0.0;
  int video_frames = 0;
  nlohmann::json ToJson() const;
};

/// Runs one episode and writes result.json (always), steps.jsonl, timing.json
/// and, for the expert, expert_log.json into options.run_dir. Any exception
/// inside the episode (InputError, SimError, a planner's contract violation,
/// anything) becomes a failed result with a one-line error naming the
/// scenario file. Does not throw unless result.json itself cannot be written.
/// @param timing when not null, receives the run's timing.
EpisodeResult RunEpisode(const EpisodeOptions& options, EpisodeTiming* timing = nullptr);

/// Where the expert log of `spec` with `seed` is cached: a content address
/// over the scenario text, the seed and the occloop version, so an edited
/// scenario never reuses a stale log.
std::string ExpertLogCachePath(const std::string& cache_dir, const ScenarioSpec& spec, uint64_t seed);

}  // namespace occloop
