// Everything TrafficSim needs to start one episode, with paths already
// resolved (scenarios/ turns a scenario YAML into a SimSetup: it generates
// networks and demand, then hands plain SUMO files here).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/box.h"
#include "core/occ3d.h"

namespace occloop {

/// A scripted event on a SUMO vehicle at a given episode time.
struct SimEvent {
  enum class Kind { kLaneChange, kBrakeTo, kStop, kSpeedChange };
  Kind kind = Kind::kBrakeTo;
  double t_s = 0.0;          ///< episode time (0 = ego entered the network)
  std::string vehicle_id;    ///< a vehicle of the demand, or "lead" = the vehicle ahead of the ego at t_s
  double speed_mps = 0.0;    ///< kBrakeTo / kSpeedChange target
  double decel_mps2 = 4.5;   ///< kBrakeTo / kStop deceleration
  int lane_offset = 0;       ///< kLaneChange: +1 left, -1 right
  double duration_s = 3.0;   ///< how long the maneuver (or a stop) is held
};

/// A static prop (parked vehicle, barrier, cone, construction vehicle),
/// placed on a lane by offset, or by world pose.
struct PropSetup {
  std::string id;
  Occ3dClass cls = Occ3dClass::kBarrier;
  std::string lane_id;       ///< when non-empty, placed at lane_pos_m along this lane
  double lane_pos_m = 0.0;
  double lateral_m = 0.0;    ///< offset to the left of the lane centre
  Box box_W;                 ///< used when lane_id is empty (centre, yaw); size always used
  bool blocks_lane = true;   ///< also a stopped SUMO vehicle, so SUMO traffic sees it
};

struct EgoSetup {
  std::vector<std::string> route_edges;  ///< full route (edge ids), at least one edge
  double depart_s = 0.0;                 ///< SUMO time at which the ego is inserted
  double depart_speed_mps = 0.0;
  double depart_pos_m = 0.0;             ///< position on the first edge
  std::string depart_lane = "best";      ///< SUMO departLane value
};

struct SimSetup {
  std::string scenario_file;              ///< for error messages
  std::string net_file;                   ///< .net.xml
  std::vector<std::string> route_files;   ///< .rou.xml (demand)
  std::vector<std::string> additional_files;  ///< .poly.xml, .add.xml
  uint64_t seed = 0;
  double duration_s = 30.0;               ///< episode length after the ego enters
  EgoSetup ego;
  std::vector<SimEvent> events;
  std::vector<PropSetup> props;
  bool expert_drives_ego = true;          ///< SUMO drives the ego (the expert run)
  double agent_radius_m = 100.0;          ///< agents reported within this radius
};

}  // namespace occloop
