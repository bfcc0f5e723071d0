// What does not change during an episode: the road network's areas and the
// scenario's static props, extracted once from SUMO (sim/) and shared by the
// renderer, planner and metrics. World frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/box.h"
#include "core/geometry.h"
#include "core/occ3d.h"

namespace occloop {

enum class MapAreaKind { kLane, kJunction, kSidewalk, kCrossing, kBuilding, kVegetation, kOtherFlat, kTerrain };

struct MapArea {
  std::string id;
  MapAreaKind kind = MapAreaKind::kLane;
  std::vector<Vec2> polygon_W;  ///< simple polygon, either orientation
  double height_m = 0.0;        ///< extrusion height (buildings, vegetation), 0 for flat areas
};

struct StaticObstacle {
  std::string id;
  Occ3dClass cls = Occ3dClass::kBarrier;  ///< barrier, traffic_cone, car (parked), construction_vehicle ...
  Box box_W;
};

/// Point-in-polygon (even-odd rule).
bool PointInPolygon(const std::vector<Vec2>& polygon, const Vec2& p);

class StaticMap {
 public:
  StaticMap() = default;
  StaticMap(std::vector<MapArea> areas, std::vector<StaticObstacle> props, Polyline2 route_W);

  const std::vector<MapArea>& areas() const { return areas_; }
  const std::vector<StaticObstacle>& props() const { return props_; }
  /// The ego route's centreline (lane centre of every route edge, in order).
  const Polyline2& route_W() const { return route_W_; }

  /// True if p lies in a lane or junction polygon (the drivable area).
  /// Answers from a 0.25 m raster built at construction, so it is cheap.
  bool IsDrivable(const Vec2& p_W) const;

 private:
  void BuildDrivableRaster();

  std::vector<MapArea> areas_;
  std::vector<StaticObstacle> props_;
  Polyline2 route_W_;
  // Drivable raster.
  double raster_x0_ = 0, raster_y0_ = 0, raster_res_m_ = 0.25;
  int raster_nx_ = 0, raster_ny_ = 0;
  std::vector<uint8_t> raster_;
};

}  // namespace occloop
