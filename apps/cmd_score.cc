// `occloop score PRED_DIR`: scores predictions written to files by any model
// (another project's PyTorch PreWorld, or `occloop openloop --dump`) against a
// nuScenes/Occ3D tree and prints the same tables as `occloop openloop`.
//
//   occloop score PRED_DIR --dataroot DIR --version v1.0-xxx [--occ DIR]
//       [--split val] [-j N] [--limit N] [--copy-paste] [--resume] --out DIR
//
// PRED_DIR/<sample token>/occ.npz: `semantics` uint8 (200, 200, 16) at t and
// optional `semantics_1s`, `semantics_2s`, `semantics_3s`;
// PRED_DIR/<sample token>/traj.json: {"trajectory": [[x, y] x 6]} (metres, ego
// frame at t, 0.5 s apart). Missing or malformed files are named, counted and
// reported; the sample is left out of the metrics that need them.
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "apps/command_registry.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "openloop/evaluate.h"

namespace occloop::apps {
namespace {

const CommandRegistrar kRegistrar("score", [](CLI::App& app, int* exit_code) {
  auto o = std::make_shared<openloop::OpenLoopOptions>();
  auto pred_dir = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("score", "Score a prediction folder against a nuScenes/Occ3D tree (paper Tables 1-3, RayIoU)");
  cmd->add_option("pred_dir", *pred_dir, "prediction folder (<token>/occ.npz, <token>/traj.json)")->required();
  cmd->add_option("--dataroot", o->dataroot, "nuScenes root (holds VERSION/*.json)")->required();
  cmd->add_option("--version", o->version, "table folder, e.g. v1.0-trainval")->required();
  cmd->add_option("--occ", o->occ_dir, "Occ3D gts folder; default DATAROOT/gts");
  cmd->add_option("--split", o->split, "train, val, test, mini_train, mini_val, all, or a file of scene names")
      ->capture_default_str();
  cmd->add_option("-j,--jobs", o->jobs, "worker threads")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--limit", o->limit, "score only the first N samples (0 = all)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--copy-paste", o->copy_paste, "add the Copy&Paste row (semantics copied to 1/2/3 s) to Table 2");
  cmd->add_flag("--resume", o->resume, "continue an interrupted run in --out");
  cmd->add_option("--out", o->out_dir, "output folder")->required();
  cmd->callback([&app, o, pred_dir, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    if (!std::filesystem::is_directory(*pred_dir)) throw InputError(*pred_dir, "", "the prediction folder does not exist");
    o->model_name = "score:" + *pred_dir;
    const bool tty = ::isatty(2);
    auto last = std::make_shared<double>(-1e9);
    const openloop::OpenLoopRunResult r = openloop::RunOpenLoop(
        *o, openloop::MakeDumpPredictorFactory(*pred_dir), [tty, last](const openloop::OpenLoopProgress& p) {
          const bool end = p.done == p.total;
          if (!end && p.elapsed_s - *last < (tty ? 0.2 : 10.0)) return;
          *last = p.elapsed_s;
          std::cerr << (tty ? "\r" : "") << openloop::FormatOpenLoopProgress(p) << (tty && !end ? "" : "\n") << std::flush;
        });
    std::cout << r.markdown << "\n";
    std::cerr << "occloop: " << r.samples << " samples scored; wrote " << o->out_dir << "/tables.json and " << o->out_dir
              << "/tables.md\n"
              << openloop::FormatSkipSummary(r);
    *exit_code = 0;
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
