// `occloop openloop`: evaluates a world model on a nuScenes v1.0 tree with
// Occ3D labels and prints the paper's tables (openloop/evaluate.h):
//
//   occloop openloop --dataroot /data/nuscenes --version v1.0-trainval
//       --occ /data/nuscenes/gts --split val --model preworld:CKPT
//       [-j N] [--limit N] [--copy-paste] [--dump DIR] [--resume] --out DIR
//
// --model: preworld:CKPT, torchscript:PATH, copy-paste:<spec>, oracle (the
// ground truth, evaluation side), oracle:NXxNYxNZ (the ground truth pooled
// onto a coarser grid and back: that grid's ceiling), preworld-untrained:CONFIG
// (speed only).
// Writes OUT/tables.json, OUT/tables.md, OUT/samples.jsonl (resume journal).
#include <unistd.h>

#include <chrono>
#include <iostream>

#include "apps/command_registry.h"
#include "model/registry.h"
#include "core/log.h"
#include "openloop/evaluate.h"

namespace occloop::apps {
namespace {

/// Progress to stderr: a redrawn bar on a terminal, a line every 10 s otherwise.
std::function<void(const openloop::OpenLoopProgress&)> ProgressPrinter() {
  const bool tty = ::isatty(2);
  auto last = std::make_shared<double>(-1e9);
  return [tty, last](const openloop::OpenLoopProgress& p) {
    const bool end = p.done == p.total;
    if (!end && p.elapsed_s - *last < (tty ? 0.2 : 10.0)) return;
    *last = p.elapsed_s;
    std::cerr << (tty ? "\r" : "") << openloop::FormatOpenLoopProgress(p) << (tty && !end ? "" : "\n") << std::flush;
  };
}

int Report(const openloop::OpenLoopRunResult& r, const std::string& out) {
  std::cout << r.markdown << "\n";
  std::cerr << "occloop: " << r.samples << " samples (" << r.resumed << " from the journal); wrote " << out
            << "/tables.json and " << out << "/tables.md\n"
            << openloop::FormatSkipSummary(r);
  return 0;
}

const CommandRegistrar kRegistrar("openloop", [](CLI::App& app, int* exit_code) {
  auto o = std::make_shared<openloop::OpenLoopOptions>();
  auto model = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("openloop", "Evaluate a model open-loop on a nuScenes/Occ3D tree (paper Tables 1-3, RayIoU)");
  cmd->add_option("--dataroot", o->dataroot, "nuScenes root (holds VERSION/*.json, samples/)")->required();
  cmd->add_option("--version", o->version, "table folder, e.g. v1.0-trainval, v1.0-mini")->required();
  cmd->add_option("--occ", o->occ_dir, "Occ3D gts folder (<scene>/<token>/labels.npz); default DATAROOT/gts");
  cmd->add_option("--split", o->split, "train, val, test, mini_train, mini_val, all, or a file of scene names")
      ->capture_default_str();
  cmd->add_option("--model", *model,
                  std::string(model::kModelSpecHelp) + ", oracle (the ground truth), oracle:NXxNYxNZ (the ceiling of a grid)")
      ->required();
  cmd->add_option("-j,--jobs", o->jobs, "worker threads (each loads the model)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--limit", o->limit, "evaluate only the first N samples (0 = all)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--copy-paste", o->copy_paste, "add the Copy&Paste row (the prediction at t copied to 1/2/3 s) to Table 2");
  cmd->add_flag("--constant-velocity", o->constant_velocity,
                "add constant-velocity rows to Table 3 (the ego's velocity at t, from the previous keyframe, held for 3 s; "
                "the same samples)");
  cmd->add_option("--dump", o->dump_dir, "also write the predictions in the `occloop score` folder format");
  cmd->add_flag("--resume", o->resume, "continue an interrupted run in --out");
  cmd->add_option("--out", o->out_dir, "output folder")->required();
  cmd->callback([&app, o, model, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    o->model_name = *model;
    const openloop::PredictorFactory predictors = openloop::MakePredictorFactory(*model);
    const openloop::OpenLoopRunResult r = openloop::RunOpenLoop(*o, predictors, ProgressPrinter());
    *exit_code = Report(r, o->out_dir);
  });
  return cmd;
});

}  // namespace

}  // namespace occloop::apps
