// Small hand-made scenes for the planner tests: straight roads along +x.
#pragma once

#include <vector>

#include "core/box.h"
#include "core/occupancy.h"
#include "core/static_map.h"
#include "planner/planner.h"

namespace occloop::testing {

/// Lanes 3.2 m wide along x in [-60, 300]; lane 0 centred on y = 0, lane i on y = 3.2 i.
/// The route is lane 0's centreline.
inline StaticMap StraightRoad(int lanes, std::vector<StaticObstacle> props = {}) {
  std::vector<MapArea> areas;
  for (int i = 0; i < lanes; ++i) {
    const double y0 = 3.2 * i - 1.6, y1 = 3.2 * i + 1.6;
    areas.push_back({"lane" + std::to_string(i), MapAreaKind::kLane,
                     {Vec2(-60, y0), Vec2(300, y0), Vec2(300, y1), Vec2(-60, y1)}, 0.0});
  }
  return StaticMap(std::move(areas), std::move(props), Polyline2({Vec2(-60, 0), Vec2(300, 0)}));
}

inline Box GroundBox(double x, double y, double yaw, double length, double width, double height = 1.5) {
  Box b;
  b.center = Vec3(x, y, 0.5 * height);
  b.yaw = yaw;
  b.length = length;
  b.width = width;
  b.height = height;
  return b;
}

inline EgoState EgoAt(const Pose2& X_WE, double speed_mps) {
  EgoState e;
  e.X_WE = X_WE;
  e.speed_mps = speed_mps;
  e.v_WE = X_WE.Rotate(Vec2(speed_mps, 0.0));
  e.box_W = EgoBox(X_WE);
  return e;
}

inline AgentState Agent(const std::string& id, const Box& box_W, const Vec2& v_W) {
  AgentState a;
  a.id = id;
  a.box_W = box_W;
  a.v_W = v_W;
  a.speed_mps = v_W.norm();
  return a;
}

inline PlannerInput Input(const EgoState& ego, const Perceived* perceived, const StaticMap* map, double t_s = 0.0) {
  PlannerInput in;
  in.t_s = t_s;
  in.ego = ego;
  in.perceived = perceived;
  in.map = map;
  in.route_progress_m = map->route_W().Project(ego.X_WE.translation()).s_m;
  return in;
}

/// Free grids at t, t+1, t+2, t+3 s, centred on X_WE.
inline OccupancyForecast FreeForecast(const Pose2& X_WE, double t_s) {
  OccupancyForecast f;
  for (int k = 0; k <= 3; ++k) f.grids.push_back(OccupancyGrid::Free(X_WE, t_s + k));
  return f;
}

/// Marks voxels (i, j, k0..k1) with a label.
inline void Fill(OccupancyGrid* g, int i, int j, int k0, int k1, uint8_t label) {
  for (int k = k0; k <= k1; ++k) g->labels[g->spec.Index(i, j, k)] = label;
}

}  // namespace occloop::testing
