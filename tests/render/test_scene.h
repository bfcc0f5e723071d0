// A hand-made street for the render tests: a straight two-lane road along
// world x with sidewalks, grass beyond, a building, a parked car prop and a few
// agents. The ego sits at world (1000, 2000) heading +x. The ground class
// boundaries (|y| = 3.6 m kerb, |y| = 6.8 m back of the sidewalk) lie on
// voxel faces of the Occ3D grid, so the projection test measures how well
// images and voxels agree in frames and geometry rather than the 0.4 m
// quantisation of a class boundary running through a voxel.
#pragma once

#include <string>
#include <vector>

#include "core/static_map.h"
#include "core/world_state.h"

namespace occloop::testing {

constexpr double kEgoX = 1000.0, kEgoY = 2000.0;

inline std::vector<Vec2> RectW(double x0, double x1, double y0, double y1) {
  return {{kEgoX + x0, kEgoY + y0}, {kEgoX + x1, kEgoY + y0}, {kEgoX + x1, kEgoY + y1}, {kEgoX + x0, kEgoY + y1}};
}

/// The street; with `wall_x` > 0, a 10 m high wall across the whole view at
/// ego x in [wall_x, wall_x + 1] (|y| < 60 m).
inline StaticMap TestStreet(double wall_x = 0.0) {
  std::vector<MapArea> areas;
  areas.push_back({"lane_0", MapAreaKind::kLane, RectW(-150, 150, -3.6, 0.0), 0.0});
  areas.push_back({"lane_1", MapAreaKind::kLane, RectW(-150, 150, 0.0, 3.6), 0.0});
  areas.push_back({"sw_left", MapAreaKind::kSidewalk, RectW(-150, 150, 3.6, 6.8), 0.0});
  areas.push_back({"sw_right", MapAreaKind::kSidewalk, RectW(-150, 150, -6.8, -3.6), 0.0});
  areas.push_back({"house", MapAreaKind::kBuilding, RectW(8.2, 20.2, 10.2, 18.2), 10.0});
  areas.push_back({"hedge", MapAreaKind::kVegetation, RectW(-20.2, -8.2, -9.8, -8.2), 1.2});
  if (wall_x > 0) areas.push_back({"wall", MapAreaKind::kBuilding, RectW(wall_x, wall_x + 1.0, -60, 60), 10.0});
  std::vector<StaticObstacle> props;
  Box parked;
  parked.center = Vec3(kEgoX + 30.0, kEgoY + 2.5, 0.75);
  parked.length = 4.4;
  parked.width = 1.8;
  parked.height = 1.5;
  props.push_back({"parked", Occ3dClass::kCar, parked});
  Box cone;
  cone.center = Vec3(kEgoX + 6.0, kEgoY - 3.0, 0.35);
  cone.length = cone.width = 0.4;
  cone.height = 0.7;
  props.push_back({"cone", Occ3dClass::kTrafficCone, cone});
  Polyline2 route({{kEgoX - 150, kEgoY - 1.8}, {kEgoX + 150, kEgoY - 1.8}});
  return StaticMap(std::move(areas), std::move(props), std::move(route));
}

inline AgentState Agent(const std::string& id, Occ3dClass cls, double x, double y, double yaw, double l, double w, double h) {
  AgentState a;
  a.id = id;
  a.cls = cls;
  a.box_W.center = Vec3(kEgoX + x, kEgoY + y, 0.5 * h);
  a.box_W.yaw = yaw;
  a.box_W.length = l;
  a.box_W.width = w;
  a.box_W.height = h;
  return a;
}

inline WorldState TestState() {
  WorldState s;
  s.ego.X_WE = Pose2(kEgoX, kEgoY, 0.0);
  s.agents.push_back(Agent("bus_1", Occ3dClass::kBus, -18.0, 1.8, 0.0, 11.0, 2.5, 3.2));
  s.agents.push_back(Agent("car_1", Occ3dClass::kCar, 12.3, -1.7, 0.0, 4.5, 1.85, 1.5));
  s.agents.push_back(Agent("car_2", Occ3dClass::kCar, 24.1, 1.9, 3.1, 4.2, 1.8, 1.45));
  s.agents.push_back(Agent("ped_1", Occ3dClass::kPedestrian, 7.1, 5.1, 1.2, 0.5, 0.6, 1.75));
  s.agents.push_back(Agent("truck_1", Occ3dClass::kTruck, -9.0, -1.9, 0.05, 7.5, 2.4, 3.3));
  s.agents.push_back(Agent("moto_1", Occ3dClass::kMotorcycle, 16.7, 1.5, 0.0, 2.1, 0.8, 1.5));
  return s;
}

}  // namespace occloop::testing
