#include "runner/episode.h"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "core/time_base.h"
#include "planner/fallback_planner.h"
#include "planner/planner.h"
#include "planner/tracker.h"
#include "runner/gate_record.h"
#include "sim/traffic_sim.h"

#ifndef OCCLOOP_VERSION
#define OCCLOOP_VERSION "unknown"
#endif

namespace occloop {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

nlohmann::json PoseJson(const Pose2& X) { return {{"x", X.x}, {"y", X.y}, {"yaw", X.yaw}}; }

nlohmann::json EgoJson(const EgoState& ego) {
  nlohmann::json j = PoseJson(ego.X_WE);
  j["speed_mps"] = ego.speed_mps;
  return j;
}

struct LoopOutput {
  ClosedLoopMetrics metrics;
  ExpertLog ego_log;
  std::vector<std::string> sim_warnings;
  std::vector<nlohmann::json> step_lines;
  long steps = 0;
  double simulated_s = 0.0;
  int decisions = 0;
  double planning_ms_sum = 0.0;
  double planning_ms_max = 0.0;
};

/// The loop itself. `expert` is the reference log for a planner run; null in
/// an expert run (whose own log is its reference).
LoopOutput RunLoop(const SimSetup& setup, const std::string& planner_name, const ExpertLog* expert) {
  const bool expert_mode = setup.expert_drives_ego;
  std::unique_ptr<Planner> planner;
  if (!expert_mode) {
    planner = MakePlanner(planner_name);
    planner->Reset();
  }
  OraclePerception perception;
  Tracker tracker;

  std::unique_ptr<TrafficSim> sim = TrafficSim::Start(setup);
  const StaticMap& map = sim->static_map();
  ClosedLoopRecorder recorder(map);
  LoopOutput out;

  const WorldState* state = &sim->state();
  recorder.AddStep(*state);
  // Contract guard: the simulator must end the episode at its duration.
  const long max_steps = TimeToStep(setup.duration_s) + 2 * kStepsPerKeyframe;
  double route_s_m = -1.0;
  long step = 0;
  while (!sim->Finished()) {
    if (step > max_steps) {
      throw std::logic_error("TrafficSim did not finish after " + std::to_string(step) + " steps (duration_s " +
                             std::to_string(setup.duration_s) + ")");
    }
    const bool decision_step = step % kStepsPerKeyframe == 0;
    if (expert_mode) {
      if (decision_step) out.step_lines.push_back({{"t_s", state->t_s}, {"ego", EgoJson(state->ego)}, {"planner", kExpertPlanner}});
      state = &sim->Step();
    } else {
      if (decision_step) {
        const Clock::time_point t0 = Clock::now();
        const Perceived perceived = perception.Perceive(*state, map);
        PlannerInput input;
        input.t_s = state->t_s;
        input.ego = state->ego;
        input.perceived = &perceived;
        input.map = &map;
        input.signals = state->signals;
        if (!map.route_W().empty()) {
          route_s_m = map.route_W().Project(state->ego.X_WE.translation(), route_s_m).s_m;
          input.route_progress_m = route_s_m;
        }
        DecisionRecord record;
        record.t_s = state->t_s;
        record.candidate = planner->Plan(input);
        record.chosen = record.candidate;
        const runner_internal::GateOutcome gate = runner_internal::ReadGateOutcome(*planner);
        if (gate.gated) {
          // The gate already chose (candidate, fallback or emergency stop).
          record.candidate = gate.candidate;
          record.chosen = gate.chosen;
          record.gate_accepted = gate.accepted;
          record.reject_reason = gate.reason;
          record.fallback_status = gate.fallback_status;
          record.emergency_stop = gate.emergency_stop;
        } else if (!record.candidate.AllFinite()) {
          // An expected outcome (a model's NaN), not a crash: stop the ego.
          record.gate_accepted = false;
          record.reject_reason = "nan";
          record.emergency_stop = true;
          record.chosen = EmergencyStopTrajectory(state->ego.speed_mps, tracker.limits().max_decel_mps2);
        }
        record.planning_time_ms = 1e3 * SecondsSince(t0);
        tracker.SetTrajectory(record.chosen, state->ego.X_WE, state->t_s);
        recorder.AddDecision(record);
        nlohmann::json line = {{"t_s", state->t_s}, {"ego", EgoJson(state->ego)}, {"decision", record.ToJson()}};
        if (gate.gated) {
          line["gate"] = {{"source", gate.source},
                          {"first_failure_s", gate.first_failure_s},
                          {"fallback_detail", gate.fallback_detail}};
        }
        out.step_lines.push_back(std::move(line));
        ++out.decisions;
        out.planning_ms_sum += record.planning_time_ms;
        out.planning_ms_max = std::max(out.planning_ms_max, record.planning_time_ms);
      }
      const TrackerOutput command = tracker.Step(state->ego, state->t_s);
      state = &sim->StepWithEgo(command.X_WE, command.speed_mps);
    }
    recorder.AddStep(*state);
    ++step;
  }
  out.steps = step;
  out.simulated_s = state->t_s;
  // Through JSON (which rounds to 1e-6) so that a log used in process and one
  // read back from the expert cache are the same numbers.
  out.ego_log = ExpertLog::FromJson(recorder.EgoLog().ToJson(), "<ego log of " + setup.scenario_file + ">");
  out.metrics = recorder.Finish(expert_mode ? &out.ego_log : expert);
  out.sim_warnings = sim->sim_warnings();
  return out;
}

uint64_t Fnv1a64(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// The expert log for a planner run: from the cache, or by running the
/// expert now (and caching it).
ExpertLog ObtainExpertLog(const ScenarioSpec& spec, const SimSetup& planner_setup, uint64_t seed,
                          const std::string& cache_dir, EpisodeTiming* timing) {
  const std::string path = ExpertLogCachePath(cache_dir, spec, seed);
  if (FileExists(path)) {
    try {
      ExpertLog log = ExpertLog::FromJson(ReadJsonFile(path), path);
      timing->expert_log_cached = true;
      return log;
    } catch (const InputError& e) {
      Log().warn("ignoring a malformed expert log cache entry, recomputing it: {}", e.what());
    }
  }
  const Clock::time_point t0 = Clock::now();
  SimSetup expert_setup = planner_setup;
  expert_setup.expert_drives_ego = true;
  LoopOutput expert = RunLoop(expert_setup, kExpertPlanner, nullptr);
  WriteJsonFileAtomic(path, expert.ego_log.ToJson());
  timing->expert_wall_s = SecondsSince(t0);
  return expert.ego_log;
}

std::string DescribeException(const RunIdentity& id, const std::exception& e) {
  // InputError and SimError already name the file; anything else gets it here.
  if (dynamic_cast<const InputError*>(&e) != nullptr || dynamic_cast<const SimError*>(&e) != nullptr) return e.what();
  return id.scenario_file + ": " + e.what();
}

}  // namespace

std::vector<std::string> RunnablePlanners() {
  std::vector<std::string> names{kExpertPlanner};
  for (const std::string& n : PlannerNames()) names.push_back(n);
  return names;
}

void ValidatePlannerName(const std::string& planner) {
  const std::vector<std::string> names = RunnablePlanners();
  if (std::find(names.begin(), names.end(), planner) != names.end()) return;
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown planner \"" + planner + "\"; known planners: " + known);
}

nlohmann::json EpisodeTiming::ToJson() const {
  return {{"wall_s", wall_s},
          {"expert_wall_s", expert_wall_s},
          {"expert_log_cached", expert_log_cached},
          {"steps", steps},
          {"simulated_s", simulated_s},
          {"decisions", decisions},
          {"planning_ms_mean", planning_ms_mean},
          {"planning_ms_max", planning_ms_max}};
}

std::string ExpertLogCachePath(const std::string& cache_dir, const ScenarioSpec& spec, uint64_t seed) {
  const uint64_t h = Fnv1a64(spec.yaml_text + "\nseed=" + std::to_string(seed) + "\nversion=" OCCLOOP_VERSION);
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016" PRIx64, h);
  return (fs::path(cache_dir) / "expert" / (spec.name + "-s" + std::to_string(seed) + "-" + hex + ".json")).string();
}

EpisodeResult RunEpisode(const EpisodeOptions& options, EpisodeTiming* timing_out) {
  const Clock::time_point t0 = Clock::now();
  const RunIdentity& id = options.id;
  EpisodeTiming timing;
  EpisodeResult result;
  std::vector<nlohmann::json> step_lines;
  try {
    MakeDirs(options.run_dir);
    ValidatePlannerName(id.planner);
    const ScenarioSpec spec = LoadScenario(id.scenario_file);
    SimSetup setup = MaterialiseScenario(spec, id.seed, options.cache_dir);
    setup.expert_drives_ego = id.planner == kExpertPlanner;
    ExpertLog expert_log;
    if (!setup.expert_drives_ego) expert_log = ObtainExpertLog(spec, setup, id.seed, options.cache_dir, &timing);
    LoopOutput loop = RunLoop(setup, id.planner, setup.expert_drives_ego ? nullptr : &expert_log);
    if (setup.expert_drives_ego) {
      const nlohmann::json log_json = loop.ego_log.ToJson();
      WriteJsonFileAtomic((fs::path(options.run_dir) / "expert_log.json").string(), log_json);
      // Later planner runs of this scenario and seed use it as their reference.
      WriteJsonFileAtomic(ExpertLogCachePath(options.cache_dir, spec, id.seed), log_json);
    }
    result.id = id;
    result.ok = true;
    result.metrics = loop.metrics.ToJson();
    result.sim_warnings = loop.sim_warnings;
    step_lines = std::move(loop.step_lines);
    timing.steps = loop.steps;
    timing.simulated_s = loop.simulated_s;
    timing.decisions = loop.decisions;
    timing.planning_ms_mean = loop.decisions > 0 ? loop.planning_ms_sum / loop.decisions : 0.0;
    timing.planning_ms_max = loop.planning_ms_max;
  } catch (const std::exception& e) {
    result = FailedResult(id, DescribeException(id, e));
  } catch (...) {
    result = FailedResult(id, id.scenario_file + ": unknown exception");
  }
  if (!result.ok) Log().warn("{} ({}) failed: {}", id.run_id, id.planner, result.error);
  timing.wall_s = SecondsSince(t0);

  MakeDirs(options.run_dir);
  std::string steps_text;
  for (const nlohmann::json& line : step_lines) steps_text += line.dump() + "\n";
  WriteFileAtomic((fs::path(options.run_dir) / "steps.jsonl").string(), steps_text);
  WriteJsonFileAtomic((fs::path(options.run_dir) / "timing.json").string(), timing.ToJson());
  WriteResult(options.run_dir, result);  // last: its presence means the run is complete
  if (timing_out != nullptr) *timing_out = timing;
  return result;
}

}  // namespace occloop
