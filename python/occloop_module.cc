// The `occloop` Python module (python/README.md): run, score and check as the
// CLI's `occloop run`, `occloop score` and `occloop check` do, through the
// same library functions (RunBatch, RunOpenLoop, CheckRegression), returning
// what those commands write (summary.json, tables.json) as Python objects.
//
// Errors: occloop::InputError and std::invalid_argument (bad input, a usage
// error in the CLI: exit 2) become ValueError with the same one-line message;
// every other exception becomes RuntimeError.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "apps/loop_args.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "metrics/regression.h"
#include "model/torch_backend.h"
#include "openloop/evaluate.h"
#include "openloop/predictor.h"
#include "runner/batch.h"
#include "runner/comparison.h"
#include "runner/episode.h"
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
}
