// The closed-loop options `run` and `episode` share: --model, --perception,
// --no-gate, --render-size, --model-threads, --video, --planner-config.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "runner/loop_options.h"

namespace occloop::apps {

struct LoopArgs {
  LoopOptions loop;
  bool no_gate = false;
  std::string render_size;
  std::string planner_config_file;  ///< --planner-config (docs/planner-config.md)
};

/// "Who drives: expert, idm, ...": every runnable planner, for --planner's help.
std::string PlannerHelp();
/// --planner must name a runnable planner (a usage error, exit 2).
CLI::Validator PlannerCheck();

void AddLoopOptions(CLI::App* cmd, LoopArgs* a);

/// After parsing: the planner a --model implies (model+gate, or model with
/// --no-gate) unless --planner was given, the render size, the planner
/// config read and validated, and LoopOptions::Resolve.
/// @throws InputError for --no-gate with another planner, or a bad
///   --planner-config file (naming the file and the key).
void FinishLoopArgs(LoopArgs* a, CLI::Option* planner_opt, std::string* planner);

}  // namespace occloop::apps
