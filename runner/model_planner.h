// The planners the runner builds: MakePlanner's, plus "model" and
// "model+gate" (runner/loop_options.h), whose candidate is the world model's
// trajectory handed over before each decision.
#pragma once

#include <memory>
#include <string>

#include "core/trajectory.h"
#include "planner/planner.h"

namespace occloop {

/// Returns the trajectory set by SetNext() (the model's waypoints, or NaN
/// waypoints after a model error so that the gate rejects it as "nan").
class ModelTrajectoryPlanner final : public Planner {
 public:
  std::string name() const override { return "model"; }
  void SetNext(const Trajectory& trajectory) { next_ = trajectory; }
  /// Sets NaN waypoints: the model produced nothing usable.
  void SetFailed();
  Trajectory Plan(const PlannerInput& input) override;

 private:
  Trajectory next_;
};

/// MakePlanner(name), or for "model" / "model+gate" a ModelTrajectoryPlanner
/// (bare, or inside a GatedPlanner with default configs); *model_planner
/// points at it then (null otherwise; owned by the returned planner).
/// @throws std::invalid_argument for an unknown name.
std::unique_ptr<Planner> MakeRunnerPlanner(const std::string& name, ModelTrajectoryPlanner** model_planner);

}  // namespace occloop
