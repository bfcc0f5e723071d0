// `occloop episode SCENARIO.yaml --seed S [--planner NAME] [--model SPEC] [--perception P] --out DIR [--video]`:
// one scenario run in this process, for debugging. DIR receives result.json,
// steps.jsonl, timing.json (and expert_log.json for the expert).
#include <filesystem>
#include <iostream>

#include "apps/command_registry.h"
#include "apps/loop_args.h"
#include "core/error.h"
#include "core/log.h"
#include "render/rasteriser.h"
#include "runner/batch.h"
#include "runner/loop_options.h"
#include "runner/episode.h"

namespace occloop::apps {
namespace {

const CommandRegistrar kRegistrar("episode", [](CLI::App& app, int* exit_code) {
  struct Args {
    std::string scenario_file, planner = "expert", out, cache;
    uint64_t seed = 0;
  };
  auto args = std::make_shared<Args>();
  auto loop_args = std::make_shared<LoopArgs>();
  CLI::App* cmd = app.add_subcommand("episode", "Run one scenario closed loop (debugging)");
  cmd->add_option("scenario", args->scenario_file, "Scenario YAML")->required();
  CLI::Option* seed_opt = cmd->add_option("--seed", args->seed, "Seed (default: the scenario's)");
  CLI::Option* planner_opt =
      cmd->add_option("--planner", args->planner, PlannerHelp())->capture_default_str()->check(PlannerCheck());
  AddLoopOptions(cmd, loop_args.get());
  cmd->add_option("--out", args->out, "Run folder")->required();
  cmd->add_option("--cache", args->cache, "Generated networks and expert logs (default: OUT/../.cache)");
  cmd->callback([&app, args, loop_args, planner_opt, seed_opt, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    ValidatePlannerName(args->planner);
    FinishLoopArgs(loop_args.get(), planner_opt, &args->planner);
    EpisodeOptions options;
    options.id.scenario_file = args->scenario_file;
    options.id.planner = args->planner;
    options.id.scenario = std::filesystem::path(args->scenario_file).stem().string();
    options.id.seed = args->seed;
    try {
      const ScenarioSpec spec = LoadScenario(args->scenario_file);
      options.id.scenario = spec.name;
      options.id.scenario_type = spec.type;
      if (seed_opt->count() == 0) options.id.seed = spec.seed;
    } catch (const InputError&) {
      // RunEpisode meets the same error, records it in result.json and says it was bad input.
    }
    options.id.run_id = options.id.scenario + "-s" + std::to_string(options.id.seed);
    options.run_dir = args->out;
    options.loop = loop_args->loop;
    options.log_failure = false;  // reported below, once
    options.cache_dir = args->cache.empty() ? DefaultCacheDir(args->out) : args->cache;
    EpisodeTiming timing;
    const EpisodeResult result = RunEpisode(options, &timing);
    if (!result.ok) {
      std::cerr << "occloop: " << result.error << "\n";
      *exit_code = result.bad_input ? 2 : 1;
      return;
    }
    std::cout << result.id.run_id << " (" << result.id.planner << "): ok, " << timing.simulated_s << " s simulated in "
              << timing.wall_s << " s; " << args->out << "/result.json\n"
              << result.metrics.dump(2) << "\n";
    *exit_code = 0;
  });
  return cmd;
});
}  // namespace
}  // namespace occloop::apps
