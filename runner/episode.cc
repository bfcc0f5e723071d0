#include "runner/episode.h"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/error.h"
#include "core/hash.h"
#include "planner/planner.h"
#include "runner/episode_loop.h"
#include "runner/loop_options.h"
#include "sim/traffic_sim.h"

namespace occloop {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

std::string DescribeException(const RunIdentity& id, const std::exception& e) {
  // InputError and SimError already name the file; anything else gets it here.
  if (dynamic_cast<const InputError*>(&e) != nullptr || dynamic_cast<const SimError*>(&e) != nullptr) return e.what();
  return id.scenario_file + ": " + e.what();
}

}  // namespace

std::vector<std::string> RunnablePlanners() {
  std::vector<std::string> names{kExpertPlanner};
  for (const std::string& n : PlannerNames()) names.push_back(n);
  names.push_back(kModelPlanner);
  names.push_back(kModelGatedPlanner);
  return names;
}

void ValidatePlannerName(const std::string& planner) {
  const std::vector<std::string> names = RunnablePlanners();
  if (std::find(names.begin(), names.end(), planner) != names.end()) return;
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown planner \"" + planner + "\"; known planners: " + known);
}

void EpisodeTiming::Part::Add(double ms) {
  ++n;
  sum_ms += ms;
  max_ms = std::max(max_ms, ms);
}

nlohmann::json EpisodeTiming::Part::ToJson() const {
  return {{"n", n}, {"mean_ms", n > 0 ? sum_ms / n : 0.0}, {"max_ms", max_ms}};
}

nlohmann::json EpisodeTiming::ToJson() const {
  return {{"wall_s", wall_s},
          {"expert_wall_s", expert_wall_s},
          {"expert_log_cached", expert_log_cached},
          {"steps", steps},
          {"simulated_s", simulated_s},
          {"decisions", decisions},
          {"planning_ms_mean", planning_ms_mean},
          {"planning_ms_max", planning_ms_max},
          {"render", render.ToJson()},
          {"voxelise", voxelise.ToJson()},
          {"model", model.ToJson()},
          {"gate", gate.ToJson()},
          {"fallback", fallback.ToJson()},
          {"score", score.ToJson()},
          {"sim", sim.ToJson()},
          {"model_load_ms", model_load_ms},
          {"video_frames", video_frames}};
}

std::string ExpertLogCachePath(const std::string& cache_dir, const ScenarioSpec& spec, uint64_t seed) {
  const uint64_t h = Fnv1a64(spec.yaml_text + "\nseed=" + std::to_string(seed) + "\nversion=" OCCLOOP_VERSION);
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016" PRIx64, h);
  return (fs::path(cache_dir) / "expert" / (spec.name + "-s" + std::to_string(seed) + "-" + hex + ".json")).string();
}

EpisodeResult RunEpisode(const EpisodeOptions& options, EpisodeTiming* timing_out) {
  const Clock::time_point t0 = Clock::now();
  RunIdentity id = options.id;
  EpisodeTiming timing;
  EpisodeResult result;
  std::vector<nlohmann::json> step_lines;
  try {
    const PreparedEpisode run = PrepareEpisode(options, &id, &timing);
    LoopOutput loop = RunLoop(run.setup, run.ls, run.expert());
    result = CollectEpisode(options, run, &loop, &timing, &step_lines);
  } catch (const InputError& e) {
    result = FailedResult(id, DescribeException(id, e));
    result.bad_input = true;
  } catch (const std::exception& e) {
    result = FailedResult(id, DescribeException(id, e));
  } catch (...) {
    result = FailedResult(id, id.scenario_file + ": unknown exception");
  }
  return WriteEpisodeFiles(options, std::move(result), timing, step_lines, t0, timing_out);
}

}  // namespace occloop
