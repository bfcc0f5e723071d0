#include "runner/episode_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>

#include "core/cache_entry.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "core/time_base.h"
#include "metrics/metric_catalog.h"
#include "model/registry.h"
#include "model/world_model.h"
#include "planner/fallback_planner.h"
#include "planner/planner.h"
#include "planner/tracker.h"
#include "runner/model_fault.h"
#include "runner/model_planner.h"
#include "runner/video.h"
#include "sim/traffic_sim.h"

namespace occloop {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

nlohmann::json PoseJson(const Pose2& X) { return {{"x", X.x}, {"y", X.y}, {"yaw", X.yaw}}; }

nlohmann::json EgoJson(const EgoState& ego) {
  nlohmann::json j = PoseJson(ego.X_WE);
  j["speed_mps"] = ego.speed_mps;
  return j;
}

nlohmann::json StatusJson(const Status& st) {
  if (st.ok()) return "ok";
  return std::string(StatusCodeName(st.code())) + ": " + OneLine(st.message());
}

/// What one decision's planning step produced: the record for the recorder
/// and steps.jsonl, and what the gate (if any) decided.
struct PlanOutcome {
  DecisionRecord record;
  std::optional<GateDecision> gate;  ///< a gated planner's decision
};

}  // namespace

/// The decisions of a planner run (expert runs have none): sensors, the model
/// and its observation history, perception, planner and gate, video. One
/// Observe and one Act call per 0.5 s decision; timings and step lines go to a LoopOutput.
class Decider {
 public:
  /// `planner` is the run's planner (Reset already); a model's trajectory
  /// reaches it as PlannerInput::proposal.
  /// stage when it has one. `map` is borrowed and must outlive the Decider.
  /// @throws std::logic_error when the options use a model but ls.model is null.
  Decider(const StaticMap& map, const LoopSetup& ls, std::unique_ptr<Planner> planner,
          LoopOutput* out);

  /// The first half of the decision at `state` (`route_s_m`: the ego's arc
  /// length on the route, negative when unknown): sensors, then the model
  /// (its proposal kept for Act) or, for an external proposal, the keyframe
  /// of Observation().
  void Observe(const WorldState& state, double route_s_m, LoopOutput* out);
  /// What a model would see at the last Observe (external proposals).
  model::Observation Observation() const;
  /// The second half: perception, planner (and gate) with the model's
  /// proposal (`external` when the setup takes it from outside); the chosen
  /// trajectory goes to `tracker`, the record to `recorder`, a line to out->step_lines.
  void Act(const WorldState& state, double route_s_m, const std::optional<Trajectory>& external, Tracker* tracker,
           ClosedLoopRecorder* recorder, LoopOutput* out);

  /// At the end of the episode: closes the video (if any), counting its frames in `out`.
  void CloseVideo(LoopOutput* out);

 private:
  void Sense(const WorldState& state, LoopOutput* out);
  /// Runs the model once; returns the "model" object of the step line.
  nlohmann::json Predict(const WorldState& state, double route_s_m, LoopOutput* out);
  Perceived Perceive(const WorldState& state, LoopOutput* out);
  PlanOutcome Plan(const WorldState& state, double route_s_m, const Perceived& perceived, const Tracker& tracker,
                   LoopOutput* out);
  nlohmann::json StepLine(const WorldState& state, const PlanOutcome& plan, const nlohmann::json& model_line) const;
  void AddVideoFrame(const WorldState& state, const Perceived& perceived, const PlanOutcome& plan);

  const StaticMap& map_;
  const LoopOptions& lo_;
  std::unique_ptr<Planner> planner_;
  std::optional<Trajectory> proposal_;  ///< this decision's model trajectory (none after a failure)
  model::WorldModel* model_ = nullptr;
  bool external_ = false;                ///< LoopSetup::external_proposal
  nlohmann::json model_line_;            ///< this decision's "model" object (null without a model)
  model::RouteCommand command_ = model::RouteCommand::kStraight;  ///< for Observation()
  bool render_on_ = false;
  std::unique_ptr<Perception> perception_;
  std::unique_ptr<DecisionSensors> sensors_;
  std::unique_ptr<ObservationHistory> history_;
  std::unique_ptr<EpisodeVideo> video_;
  std::vector<Pose2> video_path_W_;  ///< the ego's pose at each video frame (the path drawn so far)
  std::optional<OccupancyForecast> last_model_occupancy_;
};

Decider::Decider(const StaticMap& map, const LoopSetup& ls, std::unique_ptr<Planner> planner,
                 LoopOutput* out)
    : map_(map), lo_(ls.loop), planner_(std::move(planner)), model_(ls.model), external_(ls.external_proposal) {
  // Sensors, model history and video (only when something needs them).
  const bool sensors_on = lo_.needs_sensors() || external_;
  if (lo_.uses_model() && model_ == nullptr) throw std::logic_error("RunLoop: --model given but no model loaded");
  if (external_ && model_ != nullptr) throw std::logic_error("RunLoop: an external proposal with a model");
  render_on_ = sensors_on && (model_ != nullptr || lo_.video || external_);
  const CameraRig rig = sensors_on ? NuScenesRig().Scaled(lo_.render_width, lo_.render_height) : CameraRig{};
  if (sensors_on) sensors_ = std::make_unique<DecisionSensors>(map_, rig, lo_.model_threads);
  if (model_ != nullptr) history_ = std::make_unique<ObservationHistory>(rig, model_->HistoryFrames());
  if (external_) history_ = std::make_unique<ObservationHistory>(rig, ls.external_history_frames);
  if (sensors_on && !ls.video_path.empty()) {
    video_ = std::make_unique<EpisodeVideo>(ls.video_path, lo_.render_width, lo_.render_height);
  }
  perception_ = MakeLoopPerception(lo_.perception, sensors_.get(), &last_model_occupancy_);
  out->scored = model_ != nullptr;
}

void Decider::Observe(const WorldState& state, double route_s_m, LoopOutput* out) {
  // 1. Sensors: the scene at this state, views, ground truth.
  Sense(state, out);
  // 2. The model, once per decision (or the keyframe an outside model sees).
  model_line_ = nullptr;
  if (model_ != nullptr) model_line_ = Predict(state, route_s_m, out);
  if (external_) {
    history_->Push(state, sensors_->views());
    command_ = RouteCommandAt(map_, state.ego, route_s_m);
  }
}

model::Observation Decider::Observation() const {
  if (!external_) throw std::logic_error("EpisodeLoop::Observation: the proposal is not external");
  return history_->Build(command_);
}

void Decider::Act(const WorldState& state, double route_s_m, const std::optional<Trajectory>& external,
                  Tracker* tracker, ClosedLoopRecorder* recorder, LoopOutput* out) {
  if (external_) proposal_ = external;
  // 3. Perception, 4. plan (and gate).
  const Clock::time_point t0 = Clock::now();
  const Perceived perceived = Perceive(state, out);
  PlanOutcome plan = Plan(state, route_s_m, perceived, *tracker, out);
  DecisionRecord& record = plan.record;
  record.planning_time_ms = 1e3 * SecondsSince(t0);
  tracker->SetTrajectory(record.chosen, state.ego.X_WE, state.t_s);
  recorder->AddDecision(record);
  nlohmann::json line = StepLine(state, plan, model_line_);
  // 5. Video frame.
  if (video_) AddVideoFrame(state, perceived, plan);
  out->step_lines.push_back(std::move(line));
  ++out->decisions;
  out->planning_ms_sum += record.planning_time_ms;
  out->planning_ms_max = std::max(out->planning_ms_max, record.planning_time_ms);
}

void Decider::CloseVideo(LoopOutput* out) {
  if (!video_) return;
  out->video_frames = video_->frames();
  video_->Close();
}

void Decider::Sense(const WorldState& state, LoopOutput* out) {
  if (!sensors_) return;
  sensors_->Update(state);
  if (render_on_) {
    sensors_->Render();
    out->render.Add(sensors_->last_render_ms());
  }
  sensors_->ComputeGroundTruth();
}

nlohmann::json Decider::Predict(const WorldState& state, double route_s_m, LoopOutput* out) {
  std::optional<model::Prediction> prediction;
  history_->Push(state, sensors_->views());
  const model::RouteCommand command = RouteCommandAt(map_, state.ego, route_s_m);
  model::Prediction p;
  const Clock::time_point tm = Clock::now();
  Status st;
  try {
    st = model_->Predict(history_->Build(command), &p);
  } catch (const std::exception& e) {
    // A model is supposed to return a Status; anything it throws is still its failure, not ours.
    st = Status(StatusCode::kInternal, std::string("model threw: ") + e.what());
  }
  const double model_ms = 1e3 * SecondsSince(tm);
  out->model.Add(model_ms);
  if (st.ok()) {
    prediction = std::move(p);
    last_model_occupancy_ = prediction->occupancy;
  } else {
    ++out->model_failures;
    Log().warn("model failed at t = {} s: {}", state.t_s, st.ToString());
  }
  const Clock::time_point ts = Clock::now();
  out->scorer.Add(sensors_->labels(), prediction ? &*prediction : nullptr);
  out->score.Add(1e3 * SecondsSince(ts));
  proposal_.reset();
  if (prediction) proposal_ = prediction->trajectory;
  return {{"status", StatusJson(st)}, {"command", static_cast<int>(command)}, {"latency_ms", model_ms}};
}

Perceived Decider::Perceive(const WorldState& state, LoopOutput* out) {
  Perceived perceived = perception_->Perceive(state, map_);
  // Ground truth and (oracle-occupancy) its forecast: one voxelise time per decision.
  if (sensors_) out->voxelise.Add(sensors_->last_voxelise_ms());
  return perceived;
}

PlanOutcome Decider::Plan(const WorldState& state, double route_s_m, const Perceived& perceived, const Tracker& tracker,
                          LoopOutput* out) {
  PlannerInput input;
  input.t_s = state.t_s;
  input.ego = state.ego;
  input.perceived = &perceived;
  input.map = &map_;
  input.signals = state.signals;
  if (route_s_m >= 0) input.route_progress_m = route_s_m;
  if (proposal_) input.proposal = &*proposal_;
  PlanOutcome plan;
  DecisionRecord& record = plan.record;
  record.t_s = state.t_s;
  PlanResult result = planner_->Plan(input);
  record.candidate = result.trajectory;
  record.chosen = result.trajectory;
  plan.gate = std::move(result.gate);
  if (plan.gate) {
    // The gate already chose (candidate, fallback or emergency stop).
    const GateDecision& gate = *plan.gate;
    record.candidate = gate.candidate;
    record.gate_accepted = gate.accepted;
    record.reject_reason = gate.reason;
    record.fallback_status = gate.fallback_status;
    record.emergency_stop = gate.emergency_stop();
    out->gate.Add(gate.gate_ms);
    if (gate.fallback_ran) out->fallback.Add(gate.fallback_ms);
  } else if (!record.candidate.AllFinite()) {
    // An expected outcome (a model's NaN), not a crash: stop the ego.
    record.gate_accepted = false;
    record.reject_reason = "nan";
    record.emergency_stop = true;
    record.chosen = EmergencyStopTrajectory(state.ego.speed_mps, tracker.limits().max_decel_mps2);
  }
  return plan;
}

nlohmann::json Decider::StepLine(const WorldState& state, const PlanOutcome& plan, const nlohmann::json& model_line) const {
  nlohmann::json line = {{"t_s", state.t_s}, {"ego", EgoJson(state.ego)}, {"decision", plan.record.ToJson()}};
  if (plan.gate) {
    const GateDecision& gate = *plan.gate;
    line["gate"] = {{"source", gate.source},
                    {"first_failure_s", gate.first_failure_s},
                    {"fallback_detail", gate.fallback_detail},
                    {"gate_ms", gate.gate_ms},
                    {"fallback_ms", gate.fallback_ms}};
  }
  if (!model_line.is_null()) line["model"] = model_line;
  if (sensors_) {
    line["sensors"] = {{"render_ms", render_on_ ? sensors_->last_render_ms() : 0.0},
                       {"voxelise_ms", sensors_->last_voxelise_ms()}};
  }
  return line;
}

void Decider::AddVideoFrame(const WorldState& state, const Perceived& perceived, const PlanOutcome& plan) {
  const DecisionRecord& record = plan.record;
  const OccupancyGrid* shown =
      perceived.occupancy && !perceived.occupancy->grids.empty() ? &perceived.occupancy->grids[0] : nullptr;
  std::string caption = plan.gate ? plan.gate->source : (record.emergency_stop ? "emergency_stop" : "candidate");
  if (!record.reject_reason.empty()) caption += " (" + record.reject_reason + ")";
  video_path_W_.push_back(state.ego.X_WE);
  VideoOverlay overlay;
  overlay.candidate_E.assign(record.candidate.p_E.begin(), record.candidate.p_E.end());
  overlay.chosen_E.assign(record.chosen.p_E.begin(), record.chosen.p_E.end());
  const Pose2 X_EW = state.ego.X_WE.Inverse();
  for (const Pose2& X_WE : video_path_W_) overlay.driven_E.push_back(X_EW * X_WE.translation());
  video_->AddFrame(sensors_->views(), shown, sensors_->labels().semantics, state.t_s, caption, overlay);
}


namespace {

std::unique_ptr<Planner> MakeLoopPlanner(const SimSetup& setup, const LoopSetup& ls) {
  if (setup.expert_drives_ego) return nullptr;
  std::unique_ptr<Planner> planner = MakeRunnerPlanner(ls.planner, ls.loop.planner_config);
  planner->Reset();
  return planner;
}

}  // namespace

EpisodeLoop::EpisodeLoop(const SimSetup& setup, const LoopSetup& ls, const ExpertLog* expert)
    : setup_(setup),
      expert_mode_(setup.expert_drives_ego),
      expert_(expert),
      planner_(MakeLoopPlanner(setup, ls)),
      tracker_(std::make_unique<Tracker>(ls.loop.planner_config.tracker)),
      sim_(TrafficSim::Start(setup)),
      recorder_(sim_->static_map()) {
  if (!expert_mode_) decider_ = std::make_unique<Decider>(sim_->static_map(), ls, std::move(planner_), &out_);
  state_ = &sim_->state();
  recorder_.AddStep(*state_);
  // Contract guard: the simulator must end the episode at its duration.
  max_steps_ = TimeToStep(setup.duration_s) + 2 * kStepsPerKeyframe;
}

EpisodeLoop::~EpisodeLoop() = default;

bool EpisodeLoop::finished() const { return sim_->Finished(); }

const StaticMap& EpisodeLoop::map() const { return sim_->static_map(); }

void EpisodeLoop::Observe() {
  if (finished()) throw std::logic_error("EpisodeLoop::Observe: the episode has finished");
  observed_ = true;
  if (expert_mode_) return;
  const StaticMap& map = sim_->static_map();
  if (!map.route_W().empty()) route_s_m_ = map.route_W().Project(state_->ego.X_WE.translation(), route_s_m_).s_m;
  decider_->Observe(*state_, route_s_m_, &out_);
}

model::Observation EpisodeLoop::Observation() const {
  if (!decider_) throw std::logic_error("EpisodeLoop::Observation: an expert run has no observation");
  return decider_->Observation();
}

void EpisodeLoop::Decide(const std::optional<Trajectory>& proposal) {
  if (finished()) throw std::logic_error("EpisodeLoop::Decide: the episode has finished");
  if (!observed_) throw std::logic_error("EpisodeLoop::Decide: Observe first");
  observed_ = false;
  if (expert_mode_) {
    out_.step_lines.push_back({{"t_s", state_->t_s}, {"ego", EgoJson(state_->ego)}, {"planner", kExpertPlanner}});
  } else {
    decider_->Act(*state_, route_s_m_, proposal, tracker_.get(), &recorder_, &out_);
  }
  do {
    StepOnce();
  } while (!sim_->Finished() && step_ % kStepsPerKeyframe != 0);
}

void EpisodeLoop::StepOnce() {
  if (step_ > max_steps_) {
    throw std::logic_error("TrafficSim did not finish after " + std::to_string(step_) + " steps (duration_s " +
                           std::to_string(setup_.duration_s) + ")");
  }
  if (expert_mode_) {
    state_ = &sim_->Step();
  } else {
    const Clock::time_point tsim = Clock::now();
    const TrackerOutput command = tracker_->Step(state_->ego, state_->t_s);
    state_ = &sim_->StepWithEgo(command.X_WE, command.speed_mps);
    out_.sim.Add(1e3 * SecondsSince(tsim));
  }
  recorder_.AddStep(*state_);
  ++step_;
}

LoopOutput EpisodeLoop::Finish() {
  if (finished_) throw std::logic_error("EpisodeLoop::Finish: called twice");
  finished_ = true;
  out_.steps = step_;
  out_.simulated_s = state_->t_s;
  if (decider_) decider_->CloseVideo(&out_);
  // Through JSON (which rounds to 1e-6) so that a log used in process and one
  // read back from the expert cache are the same numbers.
  out_.ego_log = ExpertLog::FromJson(recorder_.EgoLog().ToJson(), "<ego log of " + setup_.scenario_file + ">");
  out_.metrics = recorder_.Finish(expert_mode_ ? &out_.ego_log : expert_);
  out_.timeline = recorder_.Timeline(expert_mode_ ? &out_.ego_log : expert_).ToJson();
  out_.sim_warnings = sim_->sim_warnings();
  return std::move(out_);
}

LoopOutput RunLoop(const SimSetup& setup, const LoopSetup& ls, const ExpertLog* expert) {
  EpisodeLoop loop(setup, ls, expert);
  while (!loop.finished()) {
    loop.Observe();
    loop.Decide();
  }
  return loop.Finish();
}

ExpertLog ObtainExpertLog(const ScenarioSpec& spec, const SimSetup& planner_setup, uint64_t seed,
                          const std::string& cache_dir, EpisodeTiming* timing) {
  const std::string path = ExpertLogCachePath(cache_dir, spec, seed);
  const CacheEntryState cached = CheckCachedFile(path);
  if (cached == CacheEntryState::kValid) {
    try {
      ExpertLog log = ExpertLog::FromJson(ReadJsonFile(path), path);
      timing->expert_log_cached = true;
      return log;
    } catch (const InputError& e) {
      Log().warn("ignoring a malformed expert log cache entry, recomputing it: {}", e.what());
    }
  } else {
    ReportRemadeCacheEntry(cached, spec.file, "expert log", path);
  }
  const Clock::time_point t0 = Clock::now();
  SimSetup expert_setup = planner_setup;
  expert_setup.expert_drives_ego = true;
  LoopSetup expert_loop;
  expert_loop.planner = kExpertPlanner;
  LoopOutput expert = RunLoop(expert_setup, expert_loop, nullptr);
  WriteFileWithChecksum(path, expert.ego_log.ToJson().dump(2) + "\n");
  timing->expert_wall_s = SecondsSince(t0);
  return expert.ego_log;
}

PreparedEpisode::PreparedEpisode() = default;
PreparedEpisode::~PreparedEpisode() = default;
PreparedEpisode::PreparedEpisode(PreparedEpisode&&) noexcept = default;

PreparedEpisode PrepareEpisode(const EpisodeOptions& options, RunIdentity* id, EpisodeTiming* timing,
                               const LoopSetup* ls_given) {
  PreparedEpisode run;
  MakeDirs(options.run_dir);
  LoopSetup& ls = run.ls;
  if (ls_given != nullptr) {
    ls = *ls_given;
    id->perception = ls.loop.perception;
  } else {
    ls.planner = id->planner;
    ls.loop = options.loop;
    ls.loop.planner = id->planner;
    id->perception = ls.loop.perception.empty() ? (ls.loop.uses_model() ? kModelPerception : kOraclePerception)
                                                : ls.loop.perception;
    id->model = ls.loop.model_spec;
    ls.loop.Resolve();
    ls.loop.ResolveRenderSize();
    if (ls.loop.video) ls.video_path = (fs::path(options.run_dir) / "video.mp4").string();
  }
  run.spec = LoadScenario(id->scenario_file);
  run.setup = MaterialiseScenario(run.spec, id->seed, options.cache_dir);
  run.setup.expert_drives_ego = id->planner == kExpertPlanner;
  if (!run.setup.expert_drives_ego) {
    run.expert_log = ObtainExpertLog(run.spec, run.setup, id->seed, options.cache_dir, timing);
  }
  ls.model = options.model;
  if (ls.loop.uses_model() && ls.model == nullptr) {
    const Clock::time_point tl = Clock::now();
    run.own_model = model::LoadModel(ls.loop.model_spec, ls.loop.model_threads);
    timing->model_load_ms = 1e3 * SecondsSince(tl);
    ls.model = run.own_model.get();
  }
  if (const char* faults = std::getenv(kModelFaultTestHookEnv); faults != nullptr && ls.model != nullptr) {
    Log().warn("{} is set to \"{}\": the model fails on purpose at those decisions", kModelFaultTestHookEnv, faults);
    run.faulty = std::make_unique<FaultInjectingModel>(ls.model, FaultInjectingModel::ParseFaults(faults));
    ls.model = run.faulty.get();
  }
  run.id = *id;
  return run;
}

EpisodeResult CollectEpisode(const EpisodeOptions& options, const PreparedEpisode& run, LoopOutput* loop,
                             EpisodeTiming* timing, std::vector<nlohmann::json>* step_lines) {
  if (run.setup.expert_drives_ego) {
    const nlohmann::json log_json = loop->ego_log.ToJson();
    WriteJsonFileAtomic((fs::path(options.run_dir) / "expert_log.json").string(), log_json);
    // Later planner runs of this scenario and seed use it as their reference.
    WriteJsonFileAtomic(ExpertLogCachePath(options.cache_dir, run.spec, run.id.seed), log_json);
  }
  EpisodeResult result;
  result.id = run.id;
  result.ok = true;
  result.metrics = loop->metrics.ToJson();
  if (loop->scored) {
    loop->scorer.AddToMetrics(&result.metrics);
    result.metrics[metric::kModelFailures.name] = loop->model_failures;
  }
  result.sim_warnings = loop->sim_warnings;
  *step_lines = std::move(loop->step_lines);
  WriteJsonFileAtomic((fs::path(options.run_dir) / "timeline.json").string(), loop->timeline);
  timing->steps = loop->steps;
  timing->simulated_s = loop->simulated_s;
  timing->decisions = loop->decisions;
  timing->planning_ms_mean = loop->decisions > 0 ? loop->planning_ms_sum / loop->decisions : 0.0;
  timing->planning_ms_max = loop->planning_ms_max;
  timing->render = loop->render;
  timing->voxelise = loop->voxelise;
  timing->model = loop->model;
  timing->gate = loop->gate;
  timing->fallback = loop->fallback;
  timing->score = loop->score;
  timing->sim = loop->sim;
  timing->video_frames = loop->video_frames;
  return result;
}

EpisodeResult WriteEpisodeFiles(const EpisodeOptions& options, EpisodeResult result, EpisodeTiming timing,
                                const std::vector<nlohmann::json>& step_lines, Clock::time_point t0,
                                EpisodeTiming* timing_out) {
  if (!result.ok && options.log_failure) {
    Log().warn("{} ({}) failed: {}", result.id.run_id, result.id.planner, result.error);
  }
  timing.wall_s = SecondsSince(t0);

  MakeDirs(options.run_dir);
  if (!result.ok) {
    std::error_code ec;  // a failed run has no timeline (not even one of an earlier try)
    fs::remove(fs::path(options.run_dir) / "timeline.json", ec);
  }
  std::string steps_text;
  for (const nlohmann::json& line : step_lines) steps_text += line.dump() + "\n";
  WriteFileAtomic((fs::path(options.run_dir) / "steps.jsonl").string(), steps_text);
  WriteJsonFileAtomic((fs::path(options.run_dir) / "timing.json").string(), timing.ToJson());
  WriteResult(options.run_dir, result);  // last: its presence means the run is complete
  if (timing_out != nullptr) *timing_out = timing;
  return result;
}

}  // namespace occloop
