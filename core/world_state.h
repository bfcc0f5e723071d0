// What changes during an episode (MuJoCo's model/state split): the world at
// one simulation step. Produced by sim/, consumed by render/, planner/,
// metrics/ and runner/. All poses and boxes are in the world frame W.
#pragma once

#include <string>
#include <vector>

#include "core/box.h"
#include "core/occ3d.h"

namespace occloop {

struct EgoState {
  Pose2 X_WE;                 ///< rear-axle pose in world
  double speed_mps = 0.0;     ///< signed longitudinal speed
  double accel_mps2 = 0.0;    ///< longitudinal acceleration
  double yaw_rate_rps = 0.0;  ///< rad/s, counter-clockwise positive
  Vec2 v_WE = Vec2::Zero();   ///< velocity in world
  Box box_W;                  ///< the ego's box (EgoBox(X_WE))
};

struct AgentState {
  std::string id;             ///< SUMO vehicle or person id
  Occ3dClass cls = Occ3dClass::kCar;
  Box box_W;                  ///< box centre (not SUMO's front bumper), yaw, size
  double speed_mps = 0.0;
  Vec2 v_W = Vec2::Zero();    ///< velocity in world
  double accel_mps2 = 0.0;
  bool is_pedestrian = false;
};

/// A traffic light ahead of the ego on its route.
struct SignalState {
  std::string tls_id;
  char state = 'G';           ///< SUMO link state: 'r','y','g','G','o','O','s'...
  double distance_m = 0.0;    ///< along the route to the stop line
  bool IsRed() const { return state == 'r' || state == 'R' || state == 'u'; }
};

struct WorldState {
  long step = 0;              ///< simulation steps since the ego entered
  double t_s = 0.0;           ///< episode time, 0 when the ego entered the network
  EgoState ego;
  std::vector<AgentState> agents;  ///< within 100 m of the ego, sorted by id
  std::vector<SignalState> signals;
  std::string ego_lane_id;    ///< SUMO lane id the ego is on ("" when off the network)
  bool ego_in_junction = false;
  bool ego_arrived = false;   ///< the ego reached the end of its route
};

}  // namespace occloop
