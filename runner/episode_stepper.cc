#include "runner/episode_stepper.h"

#include <stdexcept>
#include <utility>
#include <vector>

#include "core/error.h"
#include "runner/batch.h"
#include "runner/episode_loop.h"
#include "scenarios/scenario.h"

namespace occloop {

namespace {

/// The identity `occloop episode` gives a lone run (apps/cmd_episode.cc).
RunIdentity StepperIdentity(const StepperOptions& o) {
  const ScenarioSpec spec = LoadScenario(o.scenario_file);
  RunIdentity id;
  id.scenario_file = o.scenario_file;
  id.planner = o.gate ? kModelGatedPlanner : kModelPlanner;
  id.scenario = spec.name;
  id.scenario_type = spec.type;
  id.seed = o.seed.value_or(spec.seed);
  id.run_id = id.scenario + "-s" + std::to_string(id.seed);
  id.model = o.model_label;
  return id;
}

/// The loop setup of an external proposal: LoopOptions::Resolve does not
/// apply (a model planner without a --model), so the options are checked here.
LoopSetup StepperLoopSetup(const StepperOptions& o, const RunIdentity& id) {
  if (o.perception != kOraclePerception && o.perception != kOracleOccupancyPerception) {
    throw std::invalid_argument("perception must be \"oracle\" or \"oracle-occupancy\" (no model occupancy from "
                                "outside), got \"" + o.perception + "\"");
  }
  if (o.render_width <= 0 || o.render_height <= 0) throw std::invalid_argument("the render size must be positive");
  if (o.threads < 1) throw std::invalid_argument("threads must be at least 1");
  if (o.history_frames < 0) throw std::invalid_argument("history_frames must not be negative");
  LoopSetup ls;
  ls.planner = id.planner;
  ls.loop.planner = id.planner;
  ls.loop.perception = o.perception;
  ls.loop.render_width = o.render_width;
  ls.loop.render_height = o.render_height;
  ls.loop.model_threads = o.threads;
  ls.loop.video = o.video;
  ls.loop.planner_config = o.planner_config;
  if (o.video) ls.video_path = o.run_dir + "/video.mp4";
  ls.external_proposal = true;
  ls.external_history_frames = o.history_frames;
  return ls;
}

const nlohmann::json& At(const nlohmann::json& j, const char* key) {
  static const nlohmann::json kNull;
  return j.contains(key) ? j.at(key) : kNull;
}

nlohmann::json RewardTerms(const ClosedLoopMetrics& before, const ClosedLoopMetrics& now,
                           const nlohmann::json& line) {
  const nlohmann::json& decision = line.at("decision");
  const nlohmann::json& gate = At(line, "gate");
  return {{"progress_m", now.progress_m - before.progress_m},
          {"distance_m", now.distance_driven_m - before.distance_driven_m},
          {"route_completion", now.route_completion - before.route_completion},
          {"collisions", static_cast<int>(now.collisions.size() - before.collisions.size())},
          {"at_fault_collisions", now.at_fault_collisions - before.at_fault_collisions},
          {"offroad_events", now.offroad_events - before.offroad_events},
          {"offroad_time_s", now.offroad_time_s - before.offroad_time_s},
          {"red_light_violations", now.red_light_violations - before.red_light_violations},
          {"gate_rejected", !decision.at("gate_accepted").get<bool>()},
          {"emergency_stop", decision.at("emergency_stop").get<bool>()},
          {"fallback_used", gate.is_object() && gate.at("source") == "fallback"}};
}

}  // namespace

EpisodeStepper::EpisodeStepper(const StepperOptions& o) : t0_(std::chrono::steady_clock::now()) {
  id_ = StepperIdentity(o);
  const LoopSetup ls = StepperLoopSetup(o, id_);
  options_.id = id_;
  options_.run_dir = o.run_dir;
  options_.cache_dir = o.cache_dir.empty() ? DefaultCacheDir(o.run_dir) : o.cache_dir;
  options_.loop = ls.loop;
  options_.log_failure = false;
  run_ = std::make_unique<PreparedEpisode>(PrepareEpisode(options_, &id_, &timing_, &ls));
  loop_ = std::make_unique<EpisodeLoop>(run_->setup, run_->ls, run_->expert());
  if (!loop_->finished()) loop_->Observe();
}

EpisodeStepper::~EpisodeStepper() = default;

bool EpisodeStepper::done() const { return failed_.has_value() || loop_->finished(); }

const WorldState& EpisodeStepper::state() const { return loop_->state(); }

model::Observation EpisodeStepper::Observation() const {
  if (done()) throw std::logic_error("EpisodeStepper::Observation: the episode is done");
  return loop_->Observation();
}

StepOutcome EpisodeStepper::Step(const std::optional<Trajectory>& proposal) {
  if (finished_) throw std::logic_error("EpisodeStepper::Step: the episode was closed");
  if (done()) throw std::logic_error("EpisodeStepper::Step: the episode is done (reset or close it)");
  StepOutcome o;
  try {
    loop_->Decide(proposal);
    const ClosedLoopMetrics now = loop_->recorder().Finish(loop_->expert());
    o.decision = loop_->output().step_lines.back();
    o.metrics = now.ToJson();
    o.reward = RewardTerms(last_metrics_, now, o.decision);
    last_metrics_ = now;
    o.done = loop_->finished();
    if (!o.done) loop_->Observe();
  } catch (const InputError& e) {
    failed_ = FailedResult(id_, e.what());
    failed_->bad_input = true;
    throw;
  } catch (const std::exception& e) {
    failed_ = FailedResult(id_, id_.scenario_file + ": " + e.what());
    throw;
  }
  return o;
}

EpisodeResult EpisodeStepper::Finish() {
  if (finished_) throw std::logic_error("EpisodeStepper::Finish: called twice");
  finished_ = true;
  EpisodeResult result;
  std::vector<nlohmann::json> step_lines;
  if (failed_) {
    result = *failed_;
    step_lines = loop_->output().step_lines;
  } else {
    try {
      LoopOutput out = loop_->Finish();
      result = CollectEpisode(options_, *run_, &out, &timing_, &step_lines);
    } catch (const std::exception& e) {
      result = FailedResult(id_, id_.scenario_file + ": " + e.what());
    }
  }
  return WriteEpisodeFiles(options_, std::move(result), timing_, step_lines, t0_, nullptr);
}

}  // namespace occloop
