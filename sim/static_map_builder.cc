#include "sim/static_map_builder.h"

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <regex>

#include "core/error.h"
#include "core/log.h"

namespace occloop {
namespace {

std::vector<Vec2> ToVec2(const libsumo::TraCIPositionVector& shape) {
  std::vector<Vec2> out;
  out.reserve(shape.value.size());
  for (const auto& p : shape.value) out.emplace_back(p.x, p.y);
  return out;
}

std::vector<Vec2> Dedupe(const std::vector<Vec2>& in) {
  std::vector<Vec2> out;
  for (const auto& p : in) {
    if (out.empty() || (p - out.back()).norm() > 1e-6) out.push_back(p);
  }
  return out;
}

void AppendPoints(std::vector<Vec2>* dst, const std::vector<Vec2>& src) {
  for (const auto& p : src) {
    if (dst->empty() || (p - dst->back()).norm() > 1e-6) dst->push_back(p);
  }
}

bool StartsWithColon(const std::string& s) { return !s.empty() && s[0] == ':'; }

std::string LaneEdge(const std::string& lane_id) {
  const auto pos = lane_id.rfind('_');
  return pos == std::string::npos ? lane_id : lane_id.substr(0, pos);
}

}  // namespace

std::vector<Vec2> BufferPolyline(const std::vector<Vec2>& line_in, double hw) {
  const std::vector<Vec2> line = Dedupe(line_in);
  const size_t n = line.size();
  if (n < 2) return {};
  std::vector<Vec2> seg_normal(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) {
    const Vec2 d = (line[i + 1] - line[i]).normalized();
    seg_normal[i] = Vec2(-d.y(), d.x());
  }
  std::vector<Vec2> left(n), right(n);
  for (size_t i = 0; i < n; ++i) {
    Vec2 nrm;
    double scale = 1.0;
    if (i == 0) {
      nrm = seg_normal[0];
    } else if (i == n - 1) {
      nrm = seg_normal[n - 2];
    } else {
      const Vec2 sum = seg_normal[i - 1] + seg_normal[i];
      if (sum.norm() < 1e-9) {
        nrm = seg_normal[i];
      } else {
        nrm = sum.normalized();
        const double c = nrm.dot(seg_normal[i]);
        scale = std::min(3.0, 1.0 / std::max(c, 1e-3));
      }
    }
    left[i] = line[i] + nrm * hw * scale;
    right[i] = line[i] - nrm * hw * scale;
  }
  std::vector<Vec2> poly = left;
  for (size_t i = n; i-- > 0;) poly.push_back(right[i]);
  return poly;
}

Pose2 PoseAlongPolyline(const std::vector<Vec2>& line, double s_m) {
  double acc = 0.0;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 d = line[i + 1] - line[i];
    const double len = d.norm();
    if (len < 1e-9) continue;
    const bool last = i + 2 == line.size();
    if (s_m <= acc + len || last) {
      const double u = std::clamp((s_m - acc) / len, 0.0, 1.0);
      const Vec2 p = line[i] + d * u;
      return {p.x(), p.y(), std::atan2(d.y(), d.x())};
    }
    acc += len;
  }
  const Vec2 p = line.empty() ? Vec2::Zero() : line.back();
  return {p.x(), p.y(), 0.0};
}

Polyline2 RouteCentreline(const std::vector<std::string>& edges, int first_lane_index) {
  if (edges.empty()) throw SimError("ego route is empty");
  const auto all_edges = libsumo::Edge::getIDList();
  for (const auto& e : edges) {
    if (std::find(all_edges.begin(), all_edges.end(), e) == all_edges.end()) {
      throw SimError("ego route edge '" + e + "' is not in the network");
    }
  }
  auto lane_of = [](const std::string& edge, int idx) { return edge + "_" + std::to_string(idx); };
  // A link from lane to the given edge, if any.
  auto link_to = [](const std::string& lane, const std::string& edge, libsumo::TraCIConnection* out) {
    for (const auto& c : libsumo::Lane::getLinks(lane)) {
      if (LaneEdge(c.approachedLane) == edge) {
        *out = c;
        return true;
      }
    }
    return false;
  };
  std::vector<Vec2> pts;
  const int n0 = libsumo::Edge::getLaneNumber(edges[0]);
  std::string cur;
  if (first_lane_index >= 0 && first_lane_index < n0) {
    cur = lane_of(edges[0], first_lane_index);
  } else {
    cur = lane_of(edges[0], 0);
    if (edges.size() > 1) {
      libsumo::TraCIConnection c;
      for (int k = 0; k < n0; ++k) {
        if (link_to(lane_of(edges[0], k), edges[1], &c)) { cur = lane_of(edges[0], k); break; }
      }
    }
  }
  for (size_t i = 0; i < edges.size(); ++i) {
    AppendPoints(&pts, ToVec2(libsumo::Lane::getShape(cur)));
    if (i + 1 == edges.size()) break;
    libsumo::TraCIConnection link;
    bool found = link_to(cur, edges[i + 1], &link);
    const int nl = libsumo::Edge::getLaneNumber(edges[i]);
    for (int k = 0; !found && k < nl; ++k) {
      const std::string alt = lane_of(edges[i], k);
      if (link_to(alt, edges[i + 1], &link)) {
        found = true;
        AppendPoints(&pts, ToVec2(libsumo::Lane::getShape(alt)));  // the lane change, joined straight
      }
    }
    if (!found) {
      throw SimError("ego route is not connected: no connection from edge '" + edges[i] + "' to edge '" + edges[i + 1] + "'");
    }
    std::string via = link.approachedInternal;
    for (int guard = 0; StartsWithColon(via) && guard < 8; ++guard) {
      AppendPoints(&pts, ToVec2(libsumo::Lane::getShape(via)));
      const auto next = libsumo::Lane::getLinks(via);
      if (next.empty()) break;
      via = next[0].approachedLane;
    }
    cur = link.approachedLane;
  }
  if (pts.size() < 2) throw SimError("ego route '" + edges[0] + "' has a degenerate lane shape");
  return Polyline2(pts);
}

bool AreaKindFromPolygonType(const std::string& type_in, MapAreaKind* kind, double* height) {
  std::string t = type_in;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  auto has = [&](const char* w) { return t.find(w) != std::string::npos; };
  if (has("building") || has("house") || has("manmade") || has("wall")) {
    *kind = MapAreaKind::kBuilding; *height = 10.0; return true;
  }
  if (has("forest") || has("wood") || has("tree") || has("vegetation") || has("scrub") || has("hedge")) {
    *kind = MapAreaKind::kVegetation; *height = 5.0; return true;
  }
  if (has("grass") || has("meadow") || has("terrain") || has("park") || has("garden") || has("farmland")) {
    *kind = MapAreaKind::kTerrain; *height = 0.0; return true;
  }
  if (has("parking") || has("plaza") || has("other_flat") || has("square")) {
    *kind = MapAreaKind::kOtherFlat; *height = 0.0; return true;
  }
  if (has("sidewalk") || has("footway")) {
    *kind = MapAreaKind::kSidewalk; *height = 0.0; return true;
  }
  return false;
}

StaticMap ExtractStaticMap(std::vector<StaticObstacle> props, Polyline2 route_W) {
  static const std::regex kCrossing(".*_c[0-9]+$");
  static const std::regex kWalkingArea(".*_w[0-9]+$");
  std::vector<MapArea> areas;
  for (const auto& lane : libsumo::Lane::getIDList()) {
    const std::string edge = libsumo::Lane::getEdgeID(lane);
    const bool internal = StartsWithColon(edge);
    MapArea a;
    a.id = lane;
    const std::vector<Vec2> shape = ToVec2(libsumo::Lane::getShape(lane));
    const double width = libsumo::Lane::getWidth(lane);
    if (internal && std::regex_match(edge, kWalkingArea)) {
      a.kind = MapAreaKind::kSidewalk;
      a.polygon_W = Dedupe(shape);
      if (a.polygon_W.size() < 3) a.polygon_W = BufferPolyline(shape, 0.5 * width);
    } else {
      if (internal && std::regex_match(edge, kCrossing)) {
        a.kind = MapAreaKind::kCrossing;
      } else {
        const auto allowed = libsumo::Lane::getAllowed(lane);
        a.kind = (allowed.size() == 1 && allowed[0] == "pedestrian") ? MapAreaKind::kSidewalk : MapAreaKind::kLane;
      }
      a.polygon_W = BufferPolyline(shape, 0.5 * width);
    }
    if (a.polygon_W.size() >= 3) areas.push_back(std::move(a));
  }
  for (const auto& j : libsumo::Junction::getIDList()) {
    if (StartsWithColon(j)) continue;
    MapArea a;
    a.id = j;
    a.kind = MapAreaKind::kJunction;
    a.polygon_W = Dedupe(ToVec2(libsumo::Junction::getShape(j)));
    if (a.polygon_W.size() >= 3) areas.push_back(std::move(a));
  }
  for (const auto& p : libsumo::Polygon::getIDList()) {
    MapArea a;
    a.id = p;
    double height = 0.0;
    const std::string type = libsumo::Polygon::getType(p);
    if (!AreaKindFromPolygonType(type, &a.kind, &height)) {
      Log().debug("static map: polygon '{}' of type '{}' not modelled", p, type);
      continue;
    }
    const std::string h = libsumo::Polygon::getParameter(p, "height");
    if (!h.empty()) {
      try { height = std::stod(h); } catch (const std::exception&) {
        throw SimError("polygon '" + p + "' has a non-numeric height parameter '" + h + "'");
      }
    }
    a.height_m = height;
    a.polygon_W = Dedupe(ToVec2(libsumo::Polygon::getShape(p)));
    if (a.polygon_W.size() >= 3) areas.push_back(std::move(a));
  }
  std::sort(areas.begin(), areas.end(), [](const MapArea& x, const MapArea& y) { return x.id < y.id; });
  return StaticMap(std::move(areas), std::move(props), std::move(route_W));
}

}  // namespace occloop
