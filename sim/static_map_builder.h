// StaticMap extraction from the running SUMO simulation (libsumo must be
// started). Used by TrafficSim::Start; exposed for tests.
#pragma once

#include <string>
#include <vector>

#include "core/static_map.h"

namespace occloop {

/// The polygon covering a polyline buffered by half_width_m on both sides
/// (mitred joints, miter length capped at 3 x half width). Consecutive
/// duplicate points are dropped; returns {} for fewer than 2 distinct points.
std::vector<Vec2> BufferPolyline(const std::vector<Vec2>& line, double half_width_m);

/// Point and heading at arc length s (clamped) along a polyline of >= 2 points.
Pose2 PoseAlongPolyline(const std::vector<Vec2>& line, double s_m);

/// The centreline of a route through the loaded network: the lane shapes of
/// the route's edges joined through the junctions' internal lanes.
/// first_lane_index < 0 picks the lowest lane of the first edge that connects
/// to the second. @throws SimError (message names the edges) when an edge is
/// unknown or two consecutive edges are not connected.
Polyline2 RouteCentreline(const std::vector<std::string>& route_edges, int first_lane_index);

/// Lanes, junctions, sidewalks, crossings, walking areas and .poly.xml
/// polygons of the loaded network, plus the given props and route.
StaticMap ExtractStaticMap(std::vector<StaticObstacle> props, Polyline2 route_W);

/// Map a SUMO polygon type ("building", "forest", ...) to an area kind;
/// false for types occloop does not model.
bool AreaKindFromPolygonType(const std::string& type, MapAreaKind* kind, double* default_height_m);

}  // namespace occloop
