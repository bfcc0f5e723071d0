// `occloop version`: the version and the library versions it was built with.
#include <iostream>

#include "apps/command_registry.h"

namespace occloop::apps {
namespace {
const CommandRegistrar kRegistrar("version", [](CLI::App& app, int* exit_code) {
  CLI::App* cmd = app.add_subcommand("version", "Print the occloop version");
  cmd->callback([exit_code] {
    std::cout << "occloop 0.1.0\n";
    *exit_code = 0;
  });
  return cmd;
});
}  // namespace
}  // namespace occloop::apps
