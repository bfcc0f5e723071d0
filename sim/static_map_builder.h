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
/// to the second. Where the lane the ego is on does not continue to the next
/// edge, the centreline changes smoothly (LaneChangeCentreline) to the
/// nearest lane that does, over kRouteLaneChangeLength_m per lane, starting
/// 10 m into the edge (10 m past first_pos_m on the first edge) and ending at
/// least 2 m (10 m where the edge is long enough) before the edge's end.
/// Among several target lanes it prefers one that continues to the edge after.
/// @throws SimError (message names the edges) when an edge is unknown or two
/// consecutive edges are not connected.
Polyline2 RouteCentreline(const std::vector<std::string>& route_edges, int first_lane_index, double first_pos_m = 0.0);

/// Length of a route lane change per lane crossed (m).
inline constexpr double kRouteLaneChangeLength_m = 25.0;

/// A path that follows from_shape up to arc length start_m, blends to
/// to_shape by end_m (smoothstep lateral profile, a point every <= 2 m,
/// the same fraction of length along both shapes), then follows to_shape to
/// its end. Pure geometry (no SUMO). @throws std::invalid_argument for a
/// shape shorter than 1e-6 m.
std::vector<Vec2> LaneChangeCentreline(const std::vector<Vec2>& from_shape, const std::vector<Vec2>& to_shape,
                                       double start_m, double end_m);

/// Lanes, junctions, sidewalks, crossings, walking areas and .poly.xml
/// polygons of the loaded network, plus the given props and route.
StaticMap ExtractStaticMap(std::vector<StaticObstacle> props, Polyline2 route_W);

/// Map a SUMO polygon type ("building", "forest", ...) to an area kind;
/// false for types occloop does not model.
bool AreaKindFromPolygonType(const std::string& type, MapAreaKind* kind, double* default_height_m);

}  // namespace occloop
