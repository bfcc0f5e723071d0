#include "runner/model_planner.h"

#include <limits>
#include <stdexcept>

#include "planner/gated_planner.h"
#include "runner/loop_options.h"

namespace occloop {

PlanResult ModelTrajectoryPlanner::Plan(const PlannerInput& input) {
  if (input.map == nullptr) throw std::invalid_argument("ModelTrajectoryPlanner::Plan: null map");
  PlanResult r;
  if (input.proposal != nullptr) {
    r.trajectory = *input.proposal;
  } else {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (Vec2& p : r.trajectory.p_E) p = Vec2(nan, nan);
  }
  return r;
}

std::unique_ptr<Planner> MakeRunnerPlanner(const std::string& name, const PlannerConfig& config) {
  if (name == kModelPlanner) return std::make_unique<ModelTrajectoryPlanner>();
  if (name == kModelGatedPlanner) {
    return std::make_unique<GatedPlanner>(std::make_unique<ModelTrajectoryPlanner>(), config.gate, config.fallback);
  }
  return MakePlanner(name, config);
}

}  // namespace occloop
