// The two interfaces the episode loop plugs parts into:
//   Perception: what the planner is told about the world at a decision.
//   Planner:    6 waypoints at 0.5 s (ego frame) every decision (2 Hz).
// The `expert` is not a Planner: in an expert run SUMO drives the ego
// (runner/ handles it); every other planner implements this interface.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/occupancy.h"
#include "core/static_map.h"
#include "core/trajectory.h"
#include "core/world_state.h"

namespace occloop {

/// What perception reports; world frame.
struct Perceived {
  double t_s = 0.0;
  std::vector<AgentState> agents;          ///< boxes and velocities of what is seen
  std::optional<OccupancyForecast> occupancy;  ///< when the perception provides occupancy
};

class Perception {
 public:
  virtual ~Perception() = default;
  virtual std::string name() const = 0;
  virtual Perceived Perceive(const WorldState& world, const StaticMap& map) = 0;
};

/// Ground truth from the simulator: every agent of the WorldState (sim/ already
/// limits them to 100 m), exact boxes and velocities, as-is; no occupancy.
class OraclePerception final : public Perception {
 public:
  std::string name() const override { return "oracle"; }
  Perceived Perceive(const WorldState& world, const StaticMap& map) override;
};

struct PlannerInput {
  double t_s = 0.0;
  EgoState ego;
  const Perceived* perceived = nullptr;      ///< borrowed for the call
  const StaticMap* map = nullptr;            ///< borrowed; route centreline in map->route_W()
  std::vector<SignalState> signals;          ///< lights ahead on the route
  double route_progress_m = 0.0;             ///< ego's arc length along map->route_W()
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string name() const = 0;
  /// Called once at the start of an episode.
  virtual void Reset() {}
  /// @throws std::invalid_argument on a contract violation (null map).
  virtual Trajectory Plan(const PlannerInput& input) = 0;
};

/// Holds the current speed and yaw rate for 3 s (ConstantVelocityTrajectory).
class ConstantVelocityPlanner final : public Planner {
 public:
  std::string name() const override { return "constant-velocity"; }
  Trajectory Plan(const PlannerInput& input) override;
};

/// Names accepted by MakePlanner (excluding "expert", which runner/ handles):
///   "constant-velocity", "idm"          the bare planners;
///   "constant-velocity+gate", "idm+gate" the same wrapped in GatedPlanner
///                                        (planner/gated_planner.h: safety gate,
///                                        OMPL fallback, emergency stop) with
///                                        default GateConfig / FallbackConfig.
/// A "+gate" planner returns a GatedPlanner, so the runner can
/// dynamic_cast<GatedPlanner*> it to read the last GateDecision.
std::vector<std::string> PlannerNames();
/// @throws std::invalid_argument for an unknown name (message lists the known ones).
std::unique_ptr<Planner> MakePlanner(const std::string& name);

}  // namespace occloop
