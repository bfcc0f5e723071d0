#include "apps/loop_args.h"

#include "core/error.h"
#include "core/image_size.h"
#include "model/registry.h"
#include "planner/planner_config.h"
#include "runner/episode.h"

namespace occloop::apps {

std::string PlannerHelp() {
  std::string names;
  for (const std::string& n : RunnablePlanners()) names += (names.empty() ? "" : ", ") + n;
  return "Who drives: " + names;
}

CLI::Validator PlannerCheck() {
  return CLI::Validator(
      [](std::string& name) -> std::string {
        try {
          ValidatePlannerName(name);
          return "";
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
      },
      "PLANNER");
}

void AddLoopOptions(CLI::App* cmd, LoopArgs* a) {
  cmd->add_option("--model", a->loop.model_spec,
                  std::string("World model: ") + model::kModelSpecHelp +
                      ". Drives as --planner model+gate unless --planner is given");
  cmd->add_option("--perception", a->loop.perception,
                  "What the planner and gate are told: oracle, oracle-occupancy (voxelised ground truth), model "
                  "(default: model with --model, else oracle)");
  cmd->add_flag("--no-gate", a->no_gate, "With --model: drive the model's trajectory raw (--planner model)");
  cmd->add_option("--render-size", a->render_size, "Camera image size WxH (default: the model's input size)");
  cmd->add_option("--model-threads", a->loop.model_threads, "Torch intra-op threads per worker (fixed so results do not depend on -j)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--video", a->loop.video, "Write video.mp4 per run (camera mosaic + BEV of perceived vs GT occupancy)");
  cmd->add_option("--planner-config", a->planner_config_file,
                  "YAML of the safety gate, fallback and tracker settings (sections gate:, fallback:, tracker:; "
                  "docs/planner-config.md; `occloop planner-config` prints the defaults)");
}

/// Resolves the planner name and the render size. @throws std::invalid_argument (exit 2 via main).
void FinishLoopArgs(LoopArgs* a, CLI::Option* planner_opt, std::string* planner) {
  if (!a->loop.model_spec.empty() && planner_opt->count() == 0) *planner = a->no_gate ? kModelPlanner : kModelGatedPlanner;
  if (a->no_gate && *planner != kModelPlanner) {
    throw InputError("--no-gate", *planner, "--no-gate drives the model raw: it goes with --model and no --planner (or --planner model)");
  }
  if (!a->render_size.empty()) ParseResolution(a->render_size, &a->loop.render_width, &a->loop.render_height);
  if (!a->planner_config_file.empty()) {
    a->loop.planner_config = LoadPlannerConfig(a->planner_config_file);
    a->loop.planner_config_file = a->planner_config_file;
  }
  a->loop.planner = *planner;
  a->loop.Resolve();
}

}  // namespace occloop::apps
