// `occloop gen SUITE --out DIR [--resolution 1600x900] [-j N] [--max-duration S]
//  [--cache DIR]`: exports a suite's expert drives as a nuScenes/Occ3D dataset
// (runner/gen_export.h; the layout is datasets/nuscenes_export.h). Rerunning
// the same command resumes: finished scenes are kept.
//
// Exit codes: 0 the dataset is written; 1 some scene failed (the others are
// kept; rerun to retry); 2 bad input (resolution, suite file).
#include <chrono>
#include <iostream>

#include "apps/command_registry.h"
#include "core/image_size.h"
#include "core/log.h"
#include "runner/gen_export.h"

namespace occloop::apps {
namespace {

struct GenArgs {
  GenExportOptions options;
  std::string resolution = "1600x900";
};

void PrintScene(const GenSceneReport& r) {
  std::cerr << "  [" << (r.entry_index + 1) << "/" << r.entries << "] " << r.run_id << ": ";
  if (r.ok) std::cerr << "ok (" << r.keyframes << " keyframes, " << r.wall_s << " s)\n";
  else std::cerr << "FAILED: " << r.error << "\n";
}

int RunGen(const GenExportOptions& options) {
  const GenExportPlan plan = PlanGenExport(options);
  const auto t0 = std::chrono::steady_clock::now();
  std::cerr << "gen " << plan.suite.name << ": " << plan.suite.entries.size() << " scenes (" << plan.done_before
            << " already done), " << options.width << "x" << options.height << ", -j " << options.jobs << "\n";
  const GenExportResult result = ExportDataset(options, plan, PrintScene);
  if (!result.complete()) {
    std::cerr << "occloop gen: " << result.failed << " of " << result.entries
              << " scenes failed; rerun the same command to retry them\n";
    return 1;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << options.out_dir << "/" << result.version << ": " << result.scenes << " scenes, " << result.keyframes
            << " keyframes, " << result.annotations << " annotations; " << wall << " s";
  if (!plan.pending.empty() && wall > 0) std::cout << " (" << result.new_keyframes / wall << " keyframes/s)";
  std::cout << "\n";
  return 0;
}

const CommandRegistrar kRegistrar("gen", [](CLI::App& app, int* exit_code) {
  auto args = std::make_shared<GenArgs>();
  GenExportOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand("gen", "Export a suite's expert drives as a nuScenes/Occ3D dataset");
  cmd->add_option("suite", o.suite_file, "Suite YAML")->required();
  cmd->add_option("--out", o.out_dir, "Dataset root")->required();
  cmd->add_option("--resolution", args->resolution, "Camera resolution WxH")->capture_default_str();
  cmd->add_option("-j,--jobs", o.jobs, "Worker processes")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-duration", o.max_duration_s, "Cap each episode at this many seconds (0 = the scenario's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--cache", o.cache_dir, "Generated networks (default: OUT/.cache)");
  cmd->callback([&app, args, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    try {
      ParseResolution(args->resolution, &args->options.width, &args->options.height);
    } catch (const std::invalid_argument& e) {
      std::cerr << "occloop: --resolution: " << e.what() << "\n";
      *exit_code = 2;
      return;
    }
    *exit_code = RunGen(args->options);
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
