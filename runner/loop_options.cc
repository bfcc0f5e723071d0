#include "runner/loop_options.h"

#include <algorithm>
#include <stdexcept>

#include "core/error.h"
#include "model/registry.h"
#include "runner/episode.h"

namespace occloop {

std::vector<std::string> PerceptionNames() {
  return {kOraclePerception, kOracleOccupancyPerception, kModelPerception};
}

void LoopOptions::Resolve() {
  ValidatePlannerName(planner);
  if (perception.empty()) perception = uses_model() ? kModelPerception : kOraclePerception;
  const std::vector<std::string> names = PerceptionNames();
  if (std::find(names.begin(), names.end(), perception) == names.end()) {
    throw std::invalid_argument("--perception: unknown perception \"" + perception +
                                "\"; known: oracle, oracle-occupancy, model");
  }
  if (model_planner() && !uses_model()) {
    throw std::invalid_argument("--planner " + planner + " needs --model SPEC");
  }
  if (perception == kModelPerception && !uses_model()) {
    throw std::invalid_argument("--perception model needs --model SPEC");
  }
  if (planner == kExpertPlanner && (uses_model() || perception != kOraclePerception)) {
    throw std::invalid_argument("--planner expert lets SUMO drive: it takes neither --model nor --perception " +
                                perception);
  }
  if (model_threads < 1) throw std::invalid_argument("--model-threads must be >= 1, got " + std::to_string(model_threads));
  if (render_width < 0 || render_height < 0 || (render_width == 0) != (render_height == 0)) {
    throw std::invalid_argument("--render-size must be WxH with both positive, got " + std::to_string(render_width) +
                                "x" + std::to_string(render_height));
  }
}

void LoopOptions::ResolveRenderSize() {
  if (!needs_sensors() || render_width != 0) return;
  if (!uses_model()) {
    render_width = kDefaultRenderWidth;
    render_height = kDefaultRenderHeight;
    return;
  }
  const std::optional<model::ImageSize> size = model::ModelInputSize(model_spec);
  if (!size) throw InputError("--model", model_spec, "a TorchScript module takes any image size: give --render-size WxH");
  render_width = size->width;
  render_height = size->height;
}

}  // namespace occloop
