// One closed-loop episode (DESIGN.md "The loop"): a scenario with a seed,
// driven by the expert (SUMO) or by a Planner through the tracker.
//
//   every 0.1 s step:   Tracker::Step -> TrafficSim::StepWithEgo -> ClosedLoopRecorder::AddStep
//   every 0.5 s (every kStepsPerKeyframe steps, from t = 0): a decision
//                       OraclePerception -> Planner::Plan -> Tracker::SetTrajectory
//                       (a non-finite trajectory is rejected: emergency stop)
//   until TrafficSim::Finished().
//
// An expert run lets SUMO drive and saves the ego log (pose every 0.1 s) as
// expert_log.json; it is the reference for log divergence and progress of
// every other planner on the same scenario and seed. A non-expert run takes
// the expert log from the expert cache (<cache>/expert/), or runs the expert
// first in this process (libsumo allows sequential simulations) and caches
// it atomically.
#pragma once

#include <cstdint>
#include <string>

#include "metrics/closed_loop.h"
#include "runner/results.h"
#include "scenarios/scenario.h"

namespace occloop {

/// The planner name that means "SUMO drives the ego".
inline constexpr const char* kExpertPlanner = "expert";

/// Every planner name `--planner` accepts: "expert" followed by PlannerNames().
std::vector<std::string> RunnablePlanners();
/// @throws std::invalid_argument for an unknown name (message lists the known ones).
void ValidatePlannerName(const std::string& planner);

struct EpisodeOptions {
  RunIdentity id;          ///< scenario file, seed, planner, names
  std::string run_dir;     ///< result.json, steps.jsonl, timing.json go here
  std::string cache_dir;   ///< MaterialiseScenario outputs and the expert cache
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
