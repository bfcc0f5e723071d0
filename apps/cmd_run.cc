// `occloop run SUITE [--planner NAME] [--model SPEC] [--perception P] -j N --out DIR [--resume]
// [--shard i/N] [--cache DIR] [--video]`: runs a suite closed loop in N worker
// processes (runner/batch.h); --model runs are gated by default (--no-gate: raw).
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "apps/command_registry.h"
#include "apps/loop_args.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "metrics/aggregate.h"
#include "render/rasteriser.h"
#include "runner/batch.h"
#include "runner/loop_options.h"
#include "runner/episode.h"
#include "runner/summary.h"

namespace occloop::apps {
namespace {

/// Prints progress to stderr: a redrawn bar on a terminal, one line per finished run otherwise.
class ProgressPrinter {
 public:
  ProgressPrinter() : tty_(::isatty(STDERR_FILENO) != 0) {}
  void operator()(const BatchEvent& e) {
    if (tty_) {
      if (e.run_finished && !e.ok) std::cerr << "\r\033[K" << ProgressLine(e.progress, e.run_id, e.ok, e.error, e.run_wall_s) << "\n";
      std::cerr << "\r\033[K" << ProgressBar(e.progress) << std::flush;
      drawn_ = true;
    } else if (e.run_finished) {
      std::cerr << ProgressLine(e.progress, e.run_id, e.ok, e.error, e.run_wall_s) << "\n";
    }
  }
  void Done() {
    if (tty_ && drawn_) std::cerr << "\n";
  }

 private:
  bool tty_;
  bool drawn_ = false;
};

const CommandRegistrar kRegistrar("run", [](CLI::App& app, int* exit_code) {
  auto options = std::make_shared<BatchOptions>();
  auto shard = std::make_shared<std::string>("0/1");
  auto loop_args = std::make_shared<LoopArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a scenario suite closed loop in worker processes");
  cmd->add_option("suite", options->suite_file, "Suite YAML (scenarios/suites/*.yaml)")->required();
  CLI::Option* planner_opt =
      cmd->add_option("--planner", options->planner, PlannerHelp())->capture_default_str()->check(PlannerCheck());
  AddLoopOptions(cmd, loop_args.get());
  cmd->add_option("-j,--jobs", options->jobs, "Worker processes")->capture_default_str();
  cmd->add_option("--out", options->out_dir, "Output folder of this run")->required();
  cmd->add_flag("--resume", options->resume, "Skip runs whose result.json has status ok");
  cmd->add_option("--shard", *shard, "Run the entries with index % N == i")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            try {
              Shard::Parse(text);
              return "";
            } catch (const std::invalid_argument& e) {
              return e.what();
            }
          },
          "i/N"));
  cmd->add_option("--episode-timeout-s", options->episode_timeout_s,
                  "Kill a worker stuck on one run this long and record the run as failed (0: no limit)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--cache", options->cache_dir, "Generated networks and expert logs (default: OUT/../.cache)");
  auto reference = std::make_shared<std::string>();
  cmd->add_option("--reference", *reference,
                  "Another run's summary.json (the expert's on this suite, say): print its suite metrics beside "
                  "this run's")
      ->check(CLI::ExistingFile);
  cmd->callback([&app, options, shard, loop_args, planner_opt, reference, exit_code] {
    // Read first: a broken reference is bad input before any run starts.
    const nlohmann::json reference_summary = reference->empty() ? nlohmann::json() : ReadJsonFile(*reference);
    if (!reference->empty() && !(reference_summary.is_object() && reference_summary.contains("metrics") &&
                                 reference_summary["metrics"].is_object())) {
      throw InputError(*reference, "metrics", "expected the summary.json of an occloop run");
    }
    options->log_level = app.get_option("--log-level")->as<std::string>();
    SetLogLevel(options->log_level);
    FinishLoopArgs(loop_args.get(), planner_opt, &options->planner);
    options->loop = loop_args->loop;
    options->shard = Shard::Parse(*shard);
    ProgressPrinter printer;
    options->on_event = [&printer](const BatchEvent& e) { printer(e); };
    const BatchReport report = RunBatch(*options);
    printer.Done();
    std::cout << SummaryTable(report.summary);
    if (!reference->empty()) std::cout << SuiteComparisonTable(report.summary, reference_summary);
    std::cout << report.executed << " runs executed";
    if (report.skipped > 0) std::cout << ", " << report.skipped << " resumed";
    std::cout << " in " << FormatDuration(report.wall_s) << " with -j " << options->jobs;
    if (report.wall_s > 0 && report.simulated_s > 0) {
      char rate[32];
      std::snprintf(rate, sizeof(rate), "%.2f", report.simulated_s / report.wall_s);
      std::cout << " (" << rate << " simulated s per wall s)";
    }
    std::cout << "; results in " << options->out_dir << "/summary.json\n";
    *exit_code = report.failed > 0 ? 1 : 0;
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
