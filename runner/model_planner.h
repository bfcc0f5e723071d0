// The planners the runner builds: MakePlanner's, plus "model" and
// "model+gate" (runner/loop_options.h), whose candidate is the world model's
// trajectory (PlannerInput::proposal).
#pragma once

#include <memory>
#include <string>

#include "core/trajectory.h"
#include "planner/planner.h"
#include "planner/planner_config.h"

namespace occloop {

/// Drives the world model's trajectory: input.proposal, or NaN waypoints when
/// there is none (the model failed) so that a gate rejects it as "nan" and an
/// ungated run stops.
class ModelTrajectoryPlanner final : public Planner {
 public:
  std::string name() const override { return "model"; }
  /// @throws std::invalid_argument for a null map.
  PlanResult Plan(const PlannerInput& input) override;
};

/// MakePlanner(name, config), or for "model" / "model+gate" a
/// ModelTrajectoryPlanner (bare, or inside a GatedPlanner with config.gate
/// and config.fallback).
/// @throws std::invalid_argument for an unknown name or an invalid config.
std::unique_ptr<Planner> MakeRunnerPlanner(const std::string& name, const PlannerConfig& config = {});

}  // namespace occloop
