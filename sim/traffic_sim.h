// TrafficSim: one SUMO simulation (libsumo, in process) for one episode.
//
// libsumo is process-global: at most one TrafficSim may exist per process
// (Start throws otherwise). Parallelism is processes (runner/).
//
// Time: 0.1 s steps. Episode time t = 0 is the step at which the ego entered
// the network; Start() advances SUMO until then.
//
// Ego: a SUMO vehicle "ego" of type nuScenes car (4.084 x 1.85 x 1.6 m),
//   SUMO's default passenger dynamics without driver imperfection (sigma 0),
//   at the speed limit (speed factor 1, no deviation).
//   expert_drives_ego = true : SUMO drives it (Step()).
//   expert_drives_ego = false: the harness places it every step with
//     StepWithEgo() (moveToXY; SUMO's speed and lane-change safety off).
// SUMO's own collision handling never removes or teleports anybody because
// of the ego; collisions are detected by occloop (planner/, metrics/).
//
// A SUMO error during a step (libsumo's TraCIException) becomes a SimError
// "<scenario>: SUMO error at t=<t> s: <SUMO's message>".
// Fault injection for tests: OCCLOOP_TEST_SUMO_FAULT=<scenario file name>:<t>
// makes the first step at episode time >= t ask SUMO about a vehicle that does
// not exist, so SUMO itself raises the error mid-episode.
#pragma once

#include <memory>
#include <string>

#include "core/static_map.h"
#include "core/world_state.h"
#include "sim/sim_setup.h"

namespace occloop {

class TrafficSim {
 public:
  /// Loads the network and demand, inserts the ego, extracts the static map.
  /// @throws SimError naming setup.scenario_file and SUMO's message (bad net,
  ///   unknown edge, unroutable ego, ego never inserted) or if another
  ///   TrafficSim is alive in this process.
  static std::unique_ptr<TrafficSim> Start(const SimSetup& setup);

  ~TrafficSim();
  TrafficSim(const TrafficSim&) = delete;
  TrafficSim& operator=(const TrafficSim&) = delete;

  const StaticMap& static_map() const;
  const WorldState& state() const;
  const SimSetup& setup() const;

  /// Expert mode: SUMO advances 0.1 s and drives the ego.
  /// @throws std::logic_error if the harness drives the ego.
  const WorldState& Step();
  /// Harness mode: places the ego at X_WE (rear axle, world) with the given
  /// speed, then advances 0.1 s. @throws std::logic_error in expert mode.
  const WorldState& StepWithEgo(const Pose2& X_WE, double speed_mps);

  /// The episode is over: duration reached or the ego arrived.
  bool Finished() const;
  /// Warnings SUMO raised that the episode result should carry (teleports,
  /// emergency braking, ...). SUMO's emergency-braking warnings about
  /// vehicles farther than agent_radius_m from the ego at that step are left
  /// out (debug log only): they are outside the episode's world. Grouped by
  /// kind (GroupWarnings), first occurrence first.
  std::vector<std::string> sim_warnings() const;

  class Impl;

 private:
  explicit TrafficSim(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Groups messages by kind: a message's kind is its text with every quoted
/// '...' part and every number replaced by '%' (SUMO's own aggregation). A
/// kind seen once keeps its message; one seen n > 1 times becomes its first
/// message followed by " (n messages of this kind)". Order of first occurrence.
std::vector<std::string> GroupWarnings(const std::vector<std::string>& messages);

/// The Occ3D class of a SUMO vehicle: the vType parameter "occ3d_class"
/// (an Occ3D class name) when set, else "construction" in the type id gives
/// construction_vehicle, else by vClass: truck -> truck, trailer -> trailer
/// (TrafficSim reports a SUMO "trailer", a truck with a trailer, as a truck
/// box plus a trailer box "<id>/trailer"), bus/coach/tram -> bus,
/// motorcycle/moped -> motorcycle, bicycle -> bicycle, pedestrian ->
/// pedestrian, rail/ship -> others, every other class -> car.
Occ3dClass Occ3dClassFromSumo(const std::string& vclass, const std::string& type_id, const std::string& occ3d_param);

}  // namespace occloop
