#include "planner/planner.h"

#include <stdexcept>

#include "planner/gated_planner.h"
#include "planner/idm_planner.h"
#include "planner/planner_config.h"

namespace occloop {

Perceived OraclePerception::Perceive(const WorldState& world, const StaticMap& /*map*/) {
  Perceived p;
  p.t_s = world.t_s;
  p.agents = world.agents;
  return p;
}

PlanResult ConstantVelocityPlanner::Plan(const PlannerInput& input) {
  if (input.map == nullptr) throw std::invalid_argument("ConstantVelocityPlanner::Plan: PlannerInput.map is null");
  return {ConstantVelocityTrajectory(input.ego.speed_mps, input.ego.yaw_rate_rps), std::nullopt};
}

namespace {
constexpr const char* kGateSuffix = "+gate";

/// The bare planners, one line each; every one also exists behind the gate (NAME+gate).
struct BasePlanner {
  const char* name;
  std::unique_ptr<Planner> (*make)();
};
constexpr BasePlanner kBasePlanners[] = {
    {"constant-velocity", [] { return std::unique_ptr<Planner>(std::make_unique<ConstantVelocityPlanner>()); }},
    {"idm", [] { return std::unique_ptr<Planner>(std::make_unique<IdmPlanner>()); }},
};

std::unique_ptr<Planner> MakeBasePlanner(const std::string& name) {
  for (const BasePlanner& p : kBasePlanners) {
    if (name == p.name) return p.make();
  }
  return nullptr;
}
}  // namespace

std::vector<std::string> PlannerNames() {
  std::vector<std::string> names;
  for (const BasePlanner& p : kBasePlanners) names.emplace_back(p.name);
  for (const BasePlanner& p : kBasePlanners) names.push_back(std::string(p.name) + kGateSuffix);
  return names;
}

std::unique_ptr<Planner> MakePlanner(const std::string& name) { return MakePlanner(name, PlannerConfig{}); }

std::unique_ptr<Planner> MakePlanner(const std::string& name, const PlannerConfig& config) {
  const std::string suffix = kGateSuffix;
  std::unique_ptr<Planner> planner;
  if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    std::unique_ptr<Planner> base = MakeBasePlanner(name.substr(0, name.size() - suffix.size()));
    if (base) planner = std::make_unique<GatedPlanner>(std::move(base), config.gate, config.fallback);
  } else {
    planner = MakeBasePlanner(name);
  }
  if (!planner) {
    std::string known;
    for (const std::string& n : PlannerNames()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown planner '" + name + "'; known planners: " + known);
  }
  return planner;
}

}  // namespace occloop
