#include "runner/episode.h"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "core/cache_entry.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/io.h"
#include "core/log.h"
#include "core/time_base.h"
#include "metrics/metric_catalog.h"
#include "model/world_model.h"
#include "planner/fallback_planner.h"
#include "planner/planner.h"
#include "planner/tracker.h"
#include "runner/decision_sensors.h"
#include "runner/model_planner.h"
#include "model/registry.h"
#include "runner/model_fault.h"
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
};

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

/// The decisions of a planner run (expert runs have none): sensors, the model
/// and its observation history, perception, planner and gate, video. One
/// Decide call per 0.5 s decision; timings and step lines go to a LoopOutput.
class Decider {
 public:
  /// `planner` is the run's planner (Reset already); a model's trajectory
  /// reaches it as PlannerInput::proposal.
  /// stage when it has one. `map` is borrowed and must outlive the Decider.
  /// @throws std::logic_error when the options use a model but ls.model is null.
  Decider(const StaticMap& map, const LoopSetup& ls, std::unique_ptr<Planner> planner,
          LoopOutput* out);

  /// One decision at `state` (`route_s_m`: the ego's arc length on the route,
  /// negative when unknown): the chosen trajectory goes to `tracker`, the
  /// record to `recorder`, a line to out->step_lines.
  void Decide(const WorldState& state, double route_s_m, Tracker* tracker, ClosedLoopRecorder* recorder, LoopOutput* out);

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
    : map_(map), lo_(ls.loop), planner_(std::move(planner)), model_(ls.model) {
  // Sensors, model history and video (only when something needs them).
  const bool sensors_on = lo_.needs_sensors();
  if (lo_.uses_model() && model_ == nullptr) throw std::logic_error("RunLoop: --model given but no model loaded");
  render_on_ = sensors_on && (model_ != nullptr || lo_.video);
  const CameraRig rig = sensors_on ? NuScenesRig().Scaled(lo_.render_width, lo_.render_height) : CameraRig{};
  if (sensors_on) sensors_ = std::make_unique<DecisionSensors>(map_, rig, lo_.model_threads);
  if (model_ != nullptr) history_ = std::make_unique<ObservationHistory>(rig, model_->HistoryFrames());
  if (sensors_on && !ls.video_path.empty()) {
    video_ = std::make_unique<EpisodeVideo>(ls.video_path, lo_.render_width, lo_.render_height);
  }
  perception_ = MakeLoopPerception(lo_.perception, sensors_.get(), &last_model_occupancy_);
  out->scored = model_ != nullptr;
}

void Decider::Decide(const WorldState& state, double route_s_m, Tracker* tracker, ClosedLoopRecorder* recorder,
                     LoopOutput* out) {
  // 1. Sensors: the scene at this state, views, ground truth.
  Sense(state, out);
  // 2. The model, once per decision.
  nlohmann::json model_line;
  if (model_ != nullptr) model_line = Predict(state, route_s_m, out);
  // 3. Perception, 4. plan (and gate).
  const Clock::time_point t0 = Clock::now();
  const Perceived perceived = Perceive(state, out);
  PlanOutcome plan = Plan(state, route_s_m, perceived, *tracker, out);
  DecisionRecord& record = plan.record;
  record.planning_time_ms = 1e3 * SecondsSince(t0);
  tracker->SetTrajectory(record.chosen, state.ego.X_WE, state.t_s);
  recorder->AddDecision(record);
  nlohmann::json line = StepLine(state, plan, model_line);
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

/// The loop itself. `expert` is the reference log for a planner run; null in
/// an expert run (whose own log is its reference).
LoopOutput RunLoop(const SimSetup& setup, const LoopSetup& ls, const ExpertLog* expert) {
  const bool expert_mode = setup.expert_drives_ego;
  std::unique_ptr<Planner> planner;
  if (!expert_mode) {
    planner = MakeRunnerPlanner(ls.planner, ls.loop.planner_config);
    planner->Reset();
  }
  Tracker tracker(ls.loop.planner_config.tracker);

  std::unique_ptr<TrafficSim> sim = TrafficSim::Start(setup);
  const StaticMap& map = sim->static_map();
  ClosedLoopRecorder recorder(map);
  LoopOutput out;
  std::unique_ptr<Decider> decider;
  if (!expert_mode) decider = std::make_unique<Decider>(map, ls, std::move(planner), &out);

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
        if (!map.route_W().empty()) route_s_m = map.route_W().Project(state->ego.X_WE.translation(), route_s_m).s_m;
        decider->Decide(*state, route_s_m, &tracker, &recorder, &out);
      }
      const Clock::time_point tsim = Clock::now();
      const TrackerOutput command = tracker.Step(state->ego, state->t_s);
      state = &sim->StepWithEgo(command.X_WE, command.speed_mps);
      out.sim.Add(1e3 * SecondsSince(tsim));
    }
    recorder.AddStep(*state);
    ++step;
  }
  out.steps = step;
  out.simulated_s = state->t_s;
  if (decider) decider->CloseVideo(&out);
  // Through JSON (which rounds to 1e-6) so that a log used in process and one
  // read back from the expert cache are the same numbers.
  out.ego_log = ExpertLog::FromJson(recorder.EgoLog().ToJson(), "<ego log of " + setup.scenario_file + ">");
  out.metrics = recorder.Finish(expert_mode ? &out.ego_log : expert);
  out.timeline = recorder.Timeline(expert_mode ? &out.ego_log : expert).ToJson();
  out.sim_warnings = sim->sim_warnings();
  return out;
}


/// The expert log for a planner run: from the cache, or by running the
/// expert now (and caching it).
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
    MakeDirs(options.run_dir);
    LoopSetup ls;
    ls.planner = id.planner;
    ls.loop = options.loop;
    ls.loop.planner = id.planner;
    id.perception = ls.loop.perception.empty() ? (ls.loop.uses_model() ? kModelPerception : kOraclePerception)
                                               : ls.loop.perception;
    id.model = ls.loop.model_spec;
    ls.loop.Resolve();
    ls.loop.ResolveRenderSize();
    if (ls.loop.video) ls.video_path = (fs::path(options.run_dir) / "video.mp4").string();
    const ScenarioSpec spec = LoadScenario(id.scenario_file);
    SimSetup setup = MaterialiseScenario(spec, id.seed, options.cache_dir);
    setup.expert_drives_ego = id.planner == kExpertPlanner;
    ExpertLog expert_log;
    if (!setup.expert_drives_ego) expert_log = ObtainExpertLog(spec, setup, id.seed, options.cache_dir, &timing);
    std::unique_ptr<model::WorldModel> own_model;
    ls.model = options.model;
    if (ls.loop.uses_model() && ls.model == nullptr) {
      const Clock::time_point tl = Clock::now();
      own_model = model::LoadModel(ls.loop.model_spec, ls.loop.model_threads);
      timing.model_load_ms = 1e3 * SecondsSince(tl);
      ls.model = own_model.get();
    }
    std::unique_ptr<FaultInjectingModel> faulty;
    if (const char* faults = std::getenv(kModelFaultTestHookEnv); faults != nullptr && ls.model != nullptr) {
      Log().warn("{} is set to \"{}\": the model fails on purpose at those decisions", kModelFaultTestHookEnv, faults);
      faulty = std::make_unique<FaultInjectingModel>(ls.model, FaultInjectingModel::ParseFaults(faults));
      ls.model = faulty.get();
    }
    LoopOutput loop = RunLoop(setup, ls, setup.expert_drives_ego ? nullptr : &expert_log);
    if (setup.expert_drives_ego) {
      const nlohmann::json log_json = loop.ego_log.ToJson();
      WriteJsonFileAtomic((fs::path(options.run_dir) / "expert_log.json").string(), log_json);
      // Later planner runs of this scenario and seed use it as their reference.
      WriteJsonFileAtomic(ExpertLogCachePath(options.cache_dir, spec, id.seed), log_json);
    }
    result.id = id;
    result.ok = true;
    result.metrics = loop.metrics.ToJson();
    if (loop.scored) {
      loop.scorer.AddToMetrics(&result.metrics);
      result.metrics[metric::kModelFailures.name] = loop.model_failures;
    }
    result.sim_warnings = loop.sim_warnings;
    step_lines = std::move(loop.step_lines);
    WriteJsonFileAtomic((fs::path(options.run_dir) / "timeline.json").string(), loop.timeline);
    timing.steps = loop.steps;
    timing.simulated_s = loop.simulated_s;
    timing.decisions = loop.decisions;
    timing.planning_ms_mean = loop.decisions > 0 ? loop.planning_ms_sum / loop.decisions : 0.0;
    timing.planning_ms_max = loop.planning_ms_max;
    timing.render = loop.render;
    timing.voxelise = loop.voxelise;
    timing.model = loop.model;
    timing.gate = loop.gate;
    timing.fallback = loop.fallback;
    timing.score = loop.score;
    timing.sim = loop.sim;
    timing.video_frames = loop.video_frames;
  } catch (const InputError& e) {
    result = FailedResult(id, DescribeException(id, e));
    result.bad_input = true;
  } catch (const std::exception& e) {
    result = FailedResult(id, DescribeException(id, e));
  } catch (...) {
    result = FailedResult(id, id.scenario_file + ": unknown exception");
  }
  if (!result.ok && options.log_failure) Log().warn("{} ({}) failed: {}", id.run_id, id.planner, result.error);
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
