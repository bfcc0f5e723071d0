// The `occloop` Python module (python/README.md): run, score and check as the
// CLI's `occloop run`, `occloop score` and `occloop check` do, through the
// same library functions (RunBatch, RunOpenLoop, CheckRegression), returning
// what those commands write (summary.json, tables.json) as Python objects;
// and `Env`, one episode stepped from Python (runner/episode_stepper.h), the
// Python trajectory in the world model's place.
//
// Errors: occloop::InputError and std::invalid_argument (bad input, a usage
// error in the CLI: exit 2) become ValueError with the same one-line message;
// every other exception becomes RuntimeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "apps/loop_args.h"
#include "core/error.h"
#include "core/image_size.h"
#include "core/io.h"
#include "core/log.h"
#include "metrics/regression.h"
#include "model/torch_backend.h"
#include "openloop/evaluate.h"
#include "openloop/predictor.h"
#include "planner/planner_config.h"
#include "runner/batch.h"
#include "runner/comparison.h"
#include "runner/episode.h"
#include "runner/episode_stepper.h"
#include "runner/progress.h"

#ifndef OCCLOOP_CLI_PATH
#error "OCCLOOP_CLI_PATH: python/CMakeLists.txt defines where the build writes the occloop binary"
#endif

namespace py = pybind11;
namespace fs = std::filesystem;

namespace occloop::python {
namespace {

/// A JSON file the library wrote, as json.load would read it.
py::object LoadJsonFile(const std::string& path) {
  const std::string text = ReadFileToString(path);
  return py::module_::import("json").attr("loads")(py::str(text));
}

/// The occloop binary that exec'd workers run: the argument, $OCCLOOP_EXE, or the one this build wrote.
std::string CliPath(const std::optional<std::string>& given) {
  if (given && !given->empty()) return *given;
  const char* env = std::getenv("OCCLOOP_EXE");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(OCCLOOP_CLI_PATH);
}

struct RunArgs {
  std::string suite;
  std::optional<std::string> planner;
  std::optional<std::string> model;
  int jobs = 1;
  std::string out;
  std::optional<std::string> perception;
  bool no_gate = false;
  std::optional<std::string> render_size;
  int model_threads = 1;
  bool video = false;
  std::optional<std::string> planner_config;
  bool resume = false;
  std::string shard = "0/1";
  std::optional<std::string> cache;
  double episode_timeout_s = 0.0;
  std::string log_level = "info";
  bool progress = false;
  std::optional<std::string> worker_exe;
};

/// BatchOptions as `occloop run` fills them from its arguments (apps/cmd_run.cc).
BatchOptions MakeBatchOptions(const RunArgs& a) {
  BatchOptions options;
  options.suite_file = a.suite;
  options.jobs = a.jobs;
  options.out_dir = a.out;
  options.resume = a.resume;
  options.cache_dir = a.cache.value_or("");
  options.episode_timeout_s = a.episode_timeout_s;
  options.log_level = a.log_level;
  options.shard = Shard::Parse(a.shard);
  if (a.jobs < 1) throw std::invalid_argument("jobs must be at least 1, got " + std::to_string(a.jobs));
  if (a.episode_timeout_s < 0) throw std::invalid_argument("episode_timeout_s must not be negative");

  apps::LoopArgs loop_args;
  loop_args.loop.model_spec = a.model.value_or("");
  loop_args.loop.perception = a.perception.value_or("");
  loop_args.no_gate = a.no_gate;
  loop_args.render_size = a.render_size.value_or("");
  loop_args.loop.model_threads = a.model_threads;
  loop_args.loop.video = a.video;
  loop_args.planner_config_file = a.planner_config.value_or("");
  // FinishLoopArgs asks whether --planner was given: the same question here.
  CLI::App parser;
  CLI::Option* planner_opt = parser.add_option("--planner", options.planner);
  if (a.planner) {
    ValidatePlannerName(*a.planner);
    options.planner = *a.planner;
    planner_opt->add_result(*a.planner);
  }
  if (a.model_threads < 1) throw std::invalid_argument("model_threads must be at least 1");
  apps::FinishLoopArgs(&loop_args, planner_opt, &options.planner);
  options.loop = loop_args.loop;
  // The CLI forks its workers (no exec) unless a model is loaded, when it
  // execs itself; from Python "itself" is the interpreter, so the exec'd
  // workers are the occloop binary.
  if (a.worker_exe || options.loop.uses_model() || model::TorchBackendLoaded()) options.worker_exe = CliPath(a.worker_exe);
  if (a.progress) {
    options.on_event = [](const BatchEvent& e) {
      if (e.run_finished) std::cerr << ProgressLine(e.progress, e.run_id, e.ok, e.error, e.run_wall_s) << "\n";
    };
  }
  return options;
}

py::object Run(const RunArgs& args) {
  SetLogLevel(args.log_level);
  const BatchOptions options = MakeBatchOptions(args);
  {
    py::gil_scoped_release release;
    RunBatch(options);
  }
  return LoadJsonFile((fs::path(options.out_dir) / "summary.json").string());
}

py::object Score(const std::string& pred_dir, const openloop::OpenLoopOptions& given, const std::string& log_level) {
  SetLogLevel(log_level);
  if (!fs::is_directory(pred_dir)) throw InputError(pred_dir, "", "the prediction folder does not exist");
  if (given.jobs < 1) throw std::invalid_argument("jobs must be at least 1, got " + std::to_string(given.jobs));
  if (given.limit < 0) throw std::invalid_argument("limit must not be negative");
  openloop::OpenLoopOptions o = given;
  o.model_name = "score:" + pred_dir;
  {
    py::gil_scoped_release release;
    openloop::RunOpenLoop(o, openloop::MakeDumpPredictorFactory(pred_dir), {});
  }
  return LoadJsonFile((fs::path(o.out_dir) / "tables.json").string());
}

std::vector<std::string> MetricList(const py::object& metric) {
  if (py::isinstance<py::str>(metric)) return {metric.cast<std::string>()};
  return metric.cast<std::vector<std::string>>();
}

py::dict ComparisonRow(const MetricComparison& c) {
  py::dict row;
  row["metric"] = c.metric;
  row["higher_is_better"] = c.higher_is_better;
  row["base_mean"] = c.base_mean;
  row["base_ci_low"] = c.base_ci_low;
  row["base_ci_high"] = c.base_ci_high;
  row["base_n"] = c.base_n;
  row["cand_mean"] = c.cand_mean;
  row["cand_ci_low"] = c.cand_ci_low;
  row["cand_ci_high"] = c.cand_ci_high;
  row["cand_n"] = c.cand_n;
  row["delta"] = c.cand_mean - c.base_mean;
  row["regressed"] = c.regressed;
  row["verdict"] = c.verdict;
  return row;
}

/// `occloop check`: the verdict, the rows of its table, the table itself and,
/// on a regression, the comparison page it writes.
py::dict Check(const RegressionCheckOptions& options, const std::optional<std::string>& report_dir) {
  const RegressionCheckResult result = CheckRegression(options);
  if (result.exit_code == 2) throw py::value_error(result.error);
  py::dict out;
  out["exit_code"] = result.exit_code;
  out["passed"] = result.exit_code == 0;
  out["verdict"] = result.exit_code == 0 ? "PASS" : "REGRESSION";
  py::list rows;
  for (const MetricComparison& c : result.rows) rows.append(ComparisonRow(c));
  out["metrics"] = rows;
  out["base_runs_failed"] = result.base_runs_failed;
  out["cand_runs_failed"] = result.cand_runs_failed;
  out["failed_runs_regressed"] = result.failed_runs_regressed;
  out["table"] = FormatRegressionTable(options, result);
  out["comparison"] = py::none();
  if (result.exit_code == 1) {
    const std::string dir = report_dir && !report_dir->empty()
                                ? *report_dir
                                : (fs::path(options.candidate_path).parent_path() / "check").string();
    try {
      out["comparison"] = WriteComparison({options.baseline_path, options.candidate_path}, dir);
    } catch (const std::exception& e) {
      Log().warn("no comparison page: {}", e.what());
    }
  }
  return out;
}

/// A JSON value as json.loads would give it.
py::object JsonToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(py::str(j.dump()));
}

template <typename T>
py::array_t<T> Array(const std::vector<py::ssize_t>& shape, const T* data) {
  py::array_t<T> a(shape);
  std::copy(data, data + a.size(), a.mutable_data());
  return a;
}

py::array_t<double> Matrix4(const Isometry3& X) {
  const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m = X.matrix();
  return Array<double>({4, 4}, m.data());
}

py::list Images(const model::ObservationFrame& frame) {
  py::list images;
  for (const model::RgbImage& im : frame.images) images.append(Array<uint8_t>({im.height, im.width, 3}, im.data.data()));
  return images;
}

const char* CommandName(model::RouteCommand c) {
  switch (c) {
    case model::RouteCommand::kLeft: return "left";
    case model::RouteCommand::kRight: return "right";
    case model::RouteCommand::kStraight: break;
  }
  return "straight";
}

/// The Env's observation dict (python/README.md "Env").
py::dict ObservationDict(const model::Observation& obs, const WorldState& state) {
  py::dict d;
  const model::ObservationFrame& now = obs.frames.at(0);
  d["images"] = Images(now);
  const size_t n = obs.rig.cameras.size();
  py::list names;
  std::vector<double> K(n * 9), X_EC(n * 16);
  for (size_t i = 0; i < n; ++i) {
    const CameraSpec& c = obs.rig.cameras[i];
    names.append(c.name);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> k = c.intrinsics.K();
    std::copy(k.data(), k.data() + 9, K.begin() + 9 * i);
    const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> x = c.X_EC.matrix();
    std::copy(x.data(), x.data() + 16, X_EC.begin() + 16 * i);
  }
  const auto ns = static_cast<py::ssize_t>(n);
  d["camera_names"] = names;
  d["intrinsics"] = Array<double>({ns, 3, 3}, K.data());
  d["cam_to_ego"] = Array<double>({ns, 4, 4}, X_EC.data());
  d["ego_to_world"] = Matrix4(now.X_WE);
  d["ego_state"] = Array<float>({model::kEgoStateDim}, obs.ego_state.data());
  d["command"] = static_cast<int>(obs.command);
  d["command_name"] = CommandName(obs.command);
  d["t_s"] = now.t_s;
  const EgoState& ego = state.ego;
  d["ego"] = py::dict(py::arg("x") = ego.X_WE.x, py::arg("y") = ego.X_WE.y, py::arg("yaw") = ego.X_WE.yaw,
                      py::arg("speed_mps") = ego.speed_mps, py::arg("accel_mps2") = ego.accel_mps2,
                      py::arg("yaw_rate_rps") = ego.yaw_rate_rps);
  py::list history;
  for (size_t f = 1; f < obs.frames.size(); ++f) {
    history.append(py::dict(py::arg("images") = Images(obs.frames[f]),
                            py::arg("ego_to_world") = Matrix4(obs.frames[f].X_WE), py::arg("t_s") = obs.frames[f].t_s));
  }
  d["history"] = history;
  return d;
}

/// A 6x2 array-like of ego-frame waypoints (metres, 0.5 s apart); None: no proposal (a model failure).
std::optional<Trajectory> ToTrajectory(const py::object& trajectory) {
  if (trajectory.is_none()) return std::nullopt;
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(trajectory);
  if (!a || a.ndim() != 2 || a.shape(0) != kHorizonWaypoints || a.shape(1) != 2) {
    throw std::invalid_argument("the trajectory must be a " + std::to_string(kHorizonWaypoints) +
                                "x2 array of ego-frame waypoints (m) at 0.5 s steps, or None");
  }
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) t.p_E[k] = Vec2(a.at(k, 0), a.at(k, 1));
  return t;
}

/// occloop.Env: a Gymnasium-style episode (reset, step, close) over EpisodeStepper.
class Env {
 public:
  explicit Env(StepperOptions options) : options_(std::move(options)) {}

  py::object Reset(std::optional<uint64_t> seed) {
    if (seed) options_.seed = *seed;
    stepper_.reset();
    {
      py::gil_scoped_release release;
      stepper_ = std::make_unique<EpisodeStepper>(options_);
    }
    return CurrentObservation();
  }

  py::tuple Step(const py::object& trajectory) {
    if (!stepper_) throw std::logic_error("Env.step before reset()");
    const std::optional<Trajectory> proposal = ToTrajectory(trajectory);
    StepOutcome o;
    {
      py::gil_scoped_release release;
      o = stepper_->Step(proposal);
    }
    py::dict info;
    info["metrics"] = JsonToPython(o.metrics);
    info["decision"] = JsonToPython(o.decision.at("decision"));
    info["gate"] = o.decision.contains("gate") ? JsonToPython(o.decision.at("gate")) : py::none();
    info["step"] = JsonToPython(o.decision);
    return py::make_tuple(CurrentObservation(), JsonToPython(o.reward), o.done, info);
  }

  py::object Close() {
    if (!stepper_ || stepper_->finished()) return py::none();
    EpisodeResult r;
    {
      py::gil_scoped_release release;
      r = stepper_->Finish();
    }
    return JsonToPython(r.ToJson());
  }

  bool done() const { return !stepper_ || stepper_->done(); }
  const StepperOptions& options() const { return options_; }

 private:
  py::object CurrentObservation() const {
    if (stepper_->done()) return py::none();
    return ObservationDict(stepper_->Observation(), stepper_->state());
  }

  StepperOptions options_;
  std::unique_ptr<EpisodeStepper> stepper_;
};

StepperOptions MakeStepperOptions(const std::string& scenario, std::optional<uint64_t> seed, const std::string& out,
                                  bool gate, const std::string& perception, const std::string& render_size,
                                  int threads, bool video, std::optional<std::string> planner_config,
                                  int history_frames, std::optional<std::string> cache) {
  StepperOptions o;
  o.scenario_file = scenario;
  o.seed = seed;
  o.run_dir = out;
  o.cache_dir = cache.value_or("");
  o.gate = gate;
  o.perception = perception;
  ParseResolution(render_size, &o.render_width, &o.render_height);
  o.threads = threads;
  o.video = video;
  if (planner_config) o.planner_config = LoadPlannerConfig(*planner_config);
  o.history_frames = history_frames;
  return o;
}

void TranslateErrors(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const py::error_already_set&) {
    throw;
  } catch (const py::builtin_exception&) {
    throw;
  } catch (const InputError& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const std::invalid_argument& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
  }
}

}  // namespace
}  // namespace occloop::python

namespace py_api = occloop::python;

PYBIND11_MODULE(occloop, m) {
  if (std::getenv("SUMO_HOME") == nullptr) setenv("SUMO_HOME", "/usr/share/sumo", 0);
  m.doc() = "occloop: closed-loop evaluation harness (run, score, check as the occloop CLI)";
  py::register_exception_translator(&py_api::TranslateErrors);

  m.def(
      "run",
      [](const std::string& suite, std::optional<std::string> planner, std::optional<std::string> model, int jobs,
         const std::string& out, std::optional<std::string> perception, bool no_gate,
         std::optional<std::string> render_size, int model_threads, bool video,
         std::optional<std::string> planner_config, bool resume, const std::string& shard,
         std::optional<std::string> cache, double episode_timeout_s, const std::string& log_level, bool progress,
         std::optional<std::string> worker_exe) {
        return py_api::Run({suite, planner, model, jobs, out, perception, no_gate, render_size, model_threads, video,
                            planner_config, resume, shard, cache, episode_timeout_s, log_level, progress,
                            worker_exe});
      },
      "Runs a suite closed loop like `occloop run` and returns its summary.json as a dict.", py::arg("suite"),
      py::arg("planner") = py::none(), py::arg("model") = py::none(), py::arg("jobs") = 1, py::kw_only(),
      py::arg("out"), py::arg("perception") = py::none(), py::arg("no_gate") = false,
      py::arg("render_size") = py::none(), py::arg("model_threads") = 1, py::arg("video") = false,
      py::arg("planner_config") = py::none(), py::arg("resume") = false, py::arg("shard") = "0/1",
      py::arg("cache") = py::none(), py::arg("episode_timeout_s") = 0.0, py::arg("log_level") = "info",
      py::arg("progress") = false, py::arg("worker_exe") = py::none());

  m.def(
      "score",
      [](const std::string& pred_dir, const std::string& dataroot, const std::string& version, const std::string& out,
         std::optional<std::string> occ, const std::string& split, int jobs, long limit, bool copy_paste, bool resume,
         const std::string& log_level) {
        occloop::openloop::OpenLoopOptions o;
        o.dataroot = dataroot;
        o.version = version;
        o.out_dir = out;
        o.occ_dir = occ.value_or("");
        o.split = split;
        o.jobs = jobs;
        o.limit = limit;
        o.copy_paste = copy_paste;
        o.resume = resume;
        return py_api::Score(pred_dir, o, log_level);
      },
      "Scores a prediction folder like `occloop score` and returns its tables.json as a dict.", py::arg("pred_dir"),
      py::kw_only(), py::arg("dataroot"), py::arg("version"), py::arg("out"), py::arg("occ") = py::none(),
      py::arg("split") = "val", py::arg("jobs") = 1, py::arg("limit") = 0, py::arg("copy_paste") = false,
      py::arg("resume") = false, py::arg("log_level") = "info");

  m.def(
      "check",
      [](const std::string& baseline, const std::string& candidate, double tolerance, const py::object& metric,
         bool allow_failed_runs, std::optional<std::string> report) {
        occloop::RegressionCheckOptions o;
        o.baseline_path = baseline;
        o.candidate_path = candidate;
        o.tolerance = tolerance;
        o.metrics = py_api::MetricList(metric);
        o.allow_failed_runs = allow_failed_runs;
        if (tolerance < 0) throw std::invalid_argument("tolerance must not be negative");
        return py_api::Check(o, report);
      },
      "Compares a candidate summary.json with a baseline like `occloop check`; returns the verdict and per-metric "
      "rows (ValueError on bad input, the CLI's exit 2).",
      py::arg("baseline"), py::arg("candidate"), py::arg("tolerance") = occloop::RegressionCheckOptions{}.tolerance,
      py::arg("metric") = py::str("collision_rate"), py::arg("allow_failed_runs") = false,
      py::arg("report") = py::none());

  py::class_<py_api::Env>(m, "Env",
                          "One closed-loop episode stepped from Python (python/README.md \"Env\"): the trajectory "
                          "given to step() is the world model's proposal of a model+gate run (gate=False: model).")
      .def(py::init([](const std::string& scenario, std::optional<uint64_t> seed, const std::string& out, bool gate,
                       const std::string& perception, const std::string& render_size, int threads, bool video,
                       std::optional<std::string> planner_config, int history_frames,
                       std::optional<std::string> cache, const std::string& log_level) {
             occloop::SetLogLevel(log_level);
             return py_api::Env(py_api::MakeStepperOptions(scenario, seed, out, gate, perception, render_size, threads,
                                                           video, planner_config, history_frames, cache));
           }),
           py::arg("scenario"), py::arg("seed") = py::none(), py::kw_only(), py::arg("out"), py::arg("gate") = true,
           py::arg("perception") = "oracle", py::arg("render_size") = "320x180", py::arg("threads") = 1,
           py::arg("video") = false, py::arg("planner_config") = py::none(), py::arg("history_frames") = 0,
           py::arg("cache") = py::none(), py::arg("log_level") = "warn")
      .def("reset", &py_api::Env::Reset, "Starts the episode (again); returns the first observation.",
           py::arg("seed") = py::none())
      .def("step", &py_api::Env::Step,
           "Drives one decision with a 6x2 ego-frame trajectory (None: a model failure); returns (observation, "
           "reward terms, done, info). The observation is None once done.",
           py::arg("trajectory"))
      .def("close", &py_api::Env::Close,
           "Writes the run folder (result.json, steps.jsonl, timing.json, timeline.json) and returns result.json "
           "as a dict; None when there is nothing to write.")
      .def_property_readonly("done", &py_api::Env::done)
      .def_property_readonly("out", [](const py_api::Env& e) { return e.options().run_dir; })
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](py_api::Env& e, py::args) { e.Close(); });
}
