// The two interfaces the episode loop plugs parts into:
//   Perception: what the planner is told about the world at a decision.
//   Planner:    every decision (2 Hz), a PlanResult: 6 waypoints at 0.5 s
//               (ego frame) to follow and, from a gated planner
//               (planner/gated_planner.h), the safety gate's GateDecision.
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
  /// A world model's trajectory for this decision (ego frame), borrowed; null
  /// when there is none or the model failed. Planners that drive a model's
  /// proposal ("model") return it; the others ignore it.
  const Trajectory* proposal = nullptr;
};

/// What the safety gate decided at one decision (GatedPlanner fills it).
struct GateDecision {
  double t_s = 0.0;
  Trajectory candidate;            ///< what the inner planner proposed (ego frame)
  Trajectory chosen;               ///< what the ego follows (ego frame)
  bool accepted = false;           ///< the gate accepted the candidate
  std::string reason;              ///< "" when accepted, else "nan", "collision", "offroad", "infeasible"
  double first_failure_s = -1.0;   ///< tau of the candidate's first gate failure; -1 when accepted
  std::string source;              ///< "candidate", "fallback", "emergency_stop"
  bool fallback_ran = false;
  /// FallbackStatusName (planner/fallback_planner.h: "exact", "approximate",
  /// "timeout", "infeasible"), "" when the fallback did not run.
  std::string fallback_status;
  std::string fallback_detail;     ///< FallbackResult.detail (iterations; "budget_exceeded" when a clock limit fired)
  long fallback_iterations = 0;    ///< FallbackResult.iterations (deterministic)
  /// An opt-in wall-clock limit ended the fallback's search before its
  /// iteration cap: this decision depends on machine speed.
  bool budget_exceeded = false;
  double gate_ms = 0.0;            ///< timings: wall clock, not deterministic
  double fallback_ms = 0.0;        ///< 0 when the fallback did not run
  double planning_time_ms = 0.0;   ///< the whole Plan() call, inner planner included
  bool emergency_stop() const { return source == "emergency_stop"; }
};

/// A planner's answer for one decision, as a value.
struct PlanResult {
  Trajectory trajectory;              ///< what the ego follows (ego frame)
  std::optional<GateDecision> gate;   ///< set by gated planners
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string name() const = 0;
  /// Called once at the start of an episode.
  virtual void Reset() {}
  /// @throws std::invalid_argument on a contract violation (null map).
  virtual PlanResult Plan(const PlannerInput& input) = 0;
};

/// Holds the current speed and yaw rate for 3 s (ConstantVelocityTrajectory).
class ConstantVelocityPlanner final : public Planner {
 public:
  std::string name() const override { return "constant-velocity"; }
  PlanResult Plan(const PlannerInput& input) override;
};

/// Names accepted by MakePlanner (excluding "expert", which runner/ handles):
///   "constant-velocity", "idm"          the bare planners;
///   "constant-velocity+gate", "idm+gate" the same wrapped in GatedPlanner
///                                        (planner/gated_planner.h: safety gate,
///                                        OMPL fallback, emergency stop) with
///                                        default GateConfig / FallbackConfig
///                                        (or a PlannerConfig's).
/// A "+gate" planner's PlanResult carries its GateDecision.
std::vector<std::string> PlannerNames();
/// @throws std::invalid_argument for an unknown name (message lists the known ones).
std::unique_ptr<Planner> MakePlanner(const std::string& name);

struct PlannerConfig;  // planner/planner_config.h
/// The same, a "+gate" planner with config.gate and config.fallback
/// (config.tracker is the runner's: it builds the Tracker).
/// @throws std::invalid_argument for an unknown name or an invalid config.
std::unique_ptr<Planner> MakePlanner(const std::string& name, const PlannerConfig& config);

}  // namespace occloop
