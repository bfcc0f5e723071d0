// Subcommands of the `occloop` CLI register themselves: each apps/cmd_*.cc
// defines one static CommandRegistrar, so adding a subcommand touches only
// its own file. A subcommand exists only when it works end to end.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <map>
#include <string>

namespace occloop::apps {

/// Adds the subcommand to `app` and returns it; the callback it sets must
/// store its exit code in *exit_code.
using CommandFactory = std::function<CLI::App*(CLI::App& app, int* exit_code)>;

std::map<std::string, CommandFactory>& CommandRegistry();

struct CommandRegistrar {
  CommandRegistrar(const std::string& name, CommandFactory factory) {
    CommandRegistry().emplace(name, std::move(factory));
  }
};

}  // namespace occloop::apps
