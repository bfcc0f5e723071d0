// The loop of one episode, one decision at a time (docs/architecture.md "The
// loop"; runner/episode.h describes the steps). Internal to runner/: RunEpisode
// drives it to the end, EpisodeStepper (runner/episode_stepper.h) one decision
// per call with the proposal handed in from outside.
//
//   EpisodeLoop loop(setup, ls, expert);        // sim started, t = 0 recorded
//   while (!loop.finished()) {
//     loop.Observe();                           // sensors, the model (or the observation)
//     loop.Decide(proposal);                    // planner + gate -> tracker, then the
//   }                                           // 0.1 s steps up to the next decision
//   LoopOutput out = loop.Finish();             // metrics, timeline, ego log
//
// RunEpisode's setup (scenario, cache, expert log, model) and its files are
// here too (PrepareEpisode, CollectEpisode, WriteEpisodeFiles), so that both
// drivers write the same run folder.
#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/trajectory.h"
#include "metrics/closed_loop.h"
#include "model/world_model.h"
#include "runner/decision_sensors.h"
#include "runner/episode.h"
#include "runner/loop_options.h"
#include "sim/sim_setup.h"

namespace occloop {

class Tracker;
class TrafficSim;
class Planner;
class FaultInjectingModel;

struct LoopOutput {
  ClosedLoopMetrics metrics;
  nlohmann::json timeline;  ///< EpisodeTimeline::ToJson, for timeline.json
  ExpertLog ego_log;
  std::vector<std::string> sim_warnings;
  std::vector<nlohmann::json> step_lines;
  long steps = 0;
  double simulated_s = 0.0;
  int decisions = 0;
  double planning_ms_sum = 0.0;
  double planning_ms_max = 0.0;
  EpisodeTiming::Part render, voxelise, model, gate, fallback, score, sim;
  int video_frames = 0;
  bool scored = false;
  OccupancyScorer scorer;
  int model_failures = 0;
};

/// What a loop runs with (resolved LoopOptions, the model, the video path).
struct LoopSetup {
  std::string planner;
  LoopOptions loop;
  model::WorldModel* model = nullptr;
  std::string video_path;  ///< "" = no video
  /// The model's trajectory comes from the caller (EpisodeLoop::Decide's
  /// proposal) instead of a WorldModel: the sensors render every decision and
  /// EpisodeLoop::Observation() builds what a model would see. model is null.
  bool external_proposal = false;
  int external_history_frames = 0;  ///< history keyframes of that observation
};

class Decider;

class EpisodeLoop {
 public:
  /// Starts the simulation and records t = 0. `expert` is the reference log of
  /// a planner run (borrowed; null in an expert run, whose own log is its reference).
  /// @throws what TrafficSim::Start, MakeRunnerPlanner or the sensors throw.
  EpisodeLoop(const SimSetup& setup, const LoopSetup& ls, const ExpertLog* expert);
  ~EpisodeLoop();
  EpisodeLoop(const EpisodeLoop&) = delete;
  EpisodeLoop& operator=(const EpisodeLoop&) = delete;

  /// The simulator has finished: no decision is left.
  bool finished() const;
  const WorldState& state() const { return *state_; }
  const StaticMap& map() const;
  const ClosedLoopRecorder& recorder() const { return recorder_; }
  const LoopOutput& output() const { return out_; }
  const ExpertLog* expert() const { return expert_; }

  /// At the decision at state(): the route arc length, the sensors and the
  /// model (nothing in an expert run). Call once before each Decide.
  void Observe();
  /// What a model would see at this decision (external_proposal only; after Observe).
  /// @throws std::logic_error without external_proposal.
  model::Observation Observation() const;
  /// The decision (planner, gate, tracker, recorder, step line) with
  /// `proposal` as the model's trajectory when the setup takes it from outside
  /// (none: the model failed), then the 0.1 s steps up to the next decision or
  /// the end. @throws std::logic_error when finished, or when the simulator
  /// overruns its duration.
  void Decide(const std::optional<Trajectory>& proposal = std::nullopt);
  /// Closes the video and computes metrics, timeline and ego log (any time:
  /// an unfinished episode gives the metrics of what was driven). Once.
  LoopOutput Finish();

 private:
  void StepOnce();

  SimSetup setup_;
  bool expert_mode_ = false;
  const ExpertLog* expert_ = nullptr;
  std::unique_ptr<Planner> planner_;  ///< made before the sim starts, then handed to the decider
  std::unique_ptr<Tracker> tracker_;
  std::unique_ptr<TrafficSim> sim_;
  ClosedLoopRecorder recorder_;
  LoopOutput out_;
  std::unique_ptr<Decider> decider_;
  const WorldState* state_ = nullptr;
  long max_steps_ = 0;
  double route_s_m_ = -1.0;
  long step_ = 0;
  bool observed_ = false;
  bool finished_ = false;
};

/// The whole loop: Observe and Decide (no external proposal) until the
/// simulator finishes, then Finish.
LoopOutput RunLoop(const SimSetup& setup, const LoopSetup& ls, const ExpertLog* expert);

/// RunEpisode's setup of one run: identity, resolved loop setup, scenario,
/// simulation setup, the expert log (planner runs) and the model it loaded.
struct PreparedEpisode {
  RunIdentity id;
  LoopSetup ls;
  ScenarioSpec spec;
  SimSetup setup;
  ExpertLog expert_log;
  std::unique_ptr<model::WorldModel> own_model;
  std::unique_ptr<FaultInjectingModel> faulty;
  PreparedEpisode();
  ~PreparedEpisode();
  PreparedEpisode(PreparedEpisode&&) noexcept;
  const ExpertLog* expert() const { return setup.expert_drives_ego ? nullptr : &expert_log; }
};

/// Resolves options.loop (or, for an external proposal in `ls_given`, takes
/// it as given), loads the scenario, materialises it, obtains the expert log
/// and loads the model. `id` receives perception and model as result.json
/// records them. @throws like RunEpisode's body (InputError, SimError, ...).
PreparedEpisode PrepareEpisode(const EpisodeOptions& options, RunIdentity* id, EpisodeTiming* timing,
                               const LoopSetup* ls_given = nullptr);

/// After the loop: expert_log.json (expert runs), timeline.json, the ok
/// result and the timing figures; the step lines move to `step_lines`.
EpisodeResult CollectEpisode(const EpisodeOptions& options, const PreparedEpisode& run, LoopOutput* loop,
                             EpisodeTiming* timing, std::vector<nlohmann::json>* step_lines);

/// The files every run ends with: steps.jsonl, timing.json, result.json (last);
/// a failed run's stale timeline.json removed. timing.wall_s is measured from `t0`.
EpisodeResult WriteEpisodeFiles(const EpisodeOptions& options, EpisodeResult result, EpisodeTiming timing,
                                const std::vector<nlohmann::json>& step_lines,
                                std::chrono::steady_clock::time_point t0, EpisodeTiming* timing_out);

/// Runs the expert loop of `planner_setup` (or reads the cache) for a planner run's reference.
ExpertLog ObtainExpertLog(const ScenarioSpec& spec, const SimSetup& planner_setup, uint64_t seed,
                          const std::string& cache_dir, EpisodeTiming* timing);

}  // namespace occloop
