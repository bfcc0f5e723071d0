// `occloop planner-config [FILE]`: prints the effective planner config (the
// safety gate, the fallback, the tracker; docs/planner-config.md), every
// field: the defaults, or FILE read over them and validated, as
// `--planner-config FILE` would use it and run.yaml would record it.
#include <iostream>

#include "apps/command_registry.h"
#include "planner/planner_config.h"

namespace occloop::apps {
namespace {
const CommandRegistrar kRegistrar("planner-config", [](CLI::App& app, int* exit_code) {
  auto file = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "planner-config", "Print the effective --planner-config (gate, fallback, tracker): the defaults, or FILE over them");
  cmd->add_option("file", *file, "A --planner-config YAML file (docs/planner-config.md)");
  cmd->callback([file, exit_code] {
    const PlannerConfig config = file->empty() ? PlannerConfig{} : LoadPlannerConfig(*file);
    std::cout << PlannerConfigYaml(config);
    *exit_code = 0;
  });
  return cmd;
});
}  // namespace
}  // namespace occloop::apps
