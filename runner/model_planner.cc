#include "runner/model_planner.h"

#include <limits>
#include <stdexcept>

#include "planner/gated_planner.h"
#include "runner/loop_options.h"

namespace occloop {

void ModelTrajectoryPlanner::SetFailed() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Vec2& p : next_.p_E) p = Vec2(nan, nan);
}

Trajectory ModelTrajectoryPlanner::Plan(const PlannerInput& input) {
  if (input.map == nullptr) throw std::invalid_argument("ModelTrajectoryPlanner::Plan: null map");
  return next_;
}

std::unique_ptr<Planner> MakeRunnerPlanner(const std::string& name, ModelTrajectoryPlanner** model_planner) {
  *model_planner = nullptr;
  if (name == kModelPlanner || name == kModelGatedPlanner) {
    auto inner = std::make_unique<ModelTrajectoryPlanner>();
    *model_planner = inner.get();
    if (name == kModelPlanner) return inner;
    return std::make_unique<GatedPlanner>(std::move(inner));
  }
  return MakePlanner(name);
}

}  // namespace occloop
