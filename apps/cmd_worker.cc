// `occloop worker` (hidden): the worker process of `occloop run`
// (runner/worker.h has the protocol). Not meant to be run by hand.
#include "apps/command_registry.h"
#include "core/image_size.h"
#include "core/log.h"
#include "model/registry.h"
#include "planner/planner_config.h"
#include "runner/worker.h"

namespace occloop::apps {
namespace {
const CommandRegistrar kRegistrar("worker", [](CLI::App& app, int* exit_code) {
  auto options = std::make_shared<WorkerOptions>();
  CLI::App* cmd = app.add_subcommand("worker", "Worker process of `occloop run` (internal)");
  cmd->group("");  // hidden from --help
  cmd->add_option("--suite", options->suite_file, "Suite YAML")->required();
  cmd->add_option("--planner", options->planner, "Planner name")->required();
  cmd->add_option("--out", options->out_dir, "Batch output folder")->required();
  cmd->add_option("--cache", options->cache_dir, "Cache folder")->required();
  auto render_size = std::make_shared<std::string>();
  cmd->add_option("--perception", options->loop.perception, "Perception name");
  cmd->add_option("--model", options->loop.model_spec, std::string("World model (loaded once): ") + model::kModelSpecHelp);
  cmd->add_option("--render-size", *render_size, "WxH");
  cmd->add_option("--model-threads", options->loop.model_threads, "Torch threads");
  cmd->add_flag("--video", options->loop.video, "video.mp4 per run");
  cmd->add_option("--planner-config", options->loop.planner_config_file, "Gate, fallback and tracker settings (YAML)");
  cmd->callback([&app, options, render_size, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    if (!render_size->empty()) ParseResolution(*render_size, &options->loop.render_width, &options->loop.render_height);
    if (!options->loop.planner_config_file.empty()) {
      options->loop.planner_config = LoadPlannerConfig(options->loop.planner_config_file);
    }
    *exit_code = ServeWorkerOnStdio(*options);
  });
  return cmd;
});
}  // namespace
}  // namespace occloop::apps
