#include "sim/static_map_builder.h"

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <regex>
#include <stdexcept>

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

namespace {

double ShapeLength(const std::vector<Vec2>& shape) {
  double len = 0.0;
  for (size_t i = 0; i + 1 < shape.size(); ++i) len += (shape[i + 1] - shape[i]).norm();
  return len;
}

// The points of `shape` with arc length in (s0, s1), in order.
void AppendInterior(std::vector<Vec2>* dst, const std::vector<Vec2>& shape, double s0, double s1) {
  double acc = 0.0;
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) acc += (shape[i] - shape[i - 1]).norm();
    if (acc > s0 + 1e-6 && acc < s1 - 1e-6) AppendPoints(dst, {shape[i]});
  }
}

// A lane index from a lane id "<edge>_<index>".
int LaneIndex(const std::string& lane_id) { return std::stoi(lane_id.substr(lane_id.rfind('_') + 1)); }

}  // namespace


std::vector<Vec2> LaneChangeCentreline(const std::vector<Vec2>& from_shape, const std::vector<Vec2>& to_shape,
                                       double start_m, double end_m) {
  const double len_from = ShapeLength(from_shape), len_to = ShapeLength(to_shape);
  if (len_from < 1e-6 || len_to < 1e-6) throw std::invalid_argument("LaneChangeCentreline: degenerate lane shape");
  const double s0 = std::clamp(start_m, 0.0, len_from);
  const double s1 = std::clamp(end_m, s0, len_from);
  const double scale = len_to / len_from;  // lanes of one edge: same fraction along both
  std::vector<Vec2> out;
  AppendPoints(&out, {PoseAlongPolyline(from_shape, 0.0).translation()});
  AppendInterior(&out, from_shape, 0.0, s0);
  const double span = s1 - s0;
  const int n = std::max(1, static_cast<int>(std::ceil(span / 2.0)));  // a point every <= 2 m
  for (int k = 0; k <= n; ++k) {
    const double s = s0 + span * k / n;
    const double u = span > 1e-9 ? (s - s0) / span : 1.0;
    const double w = u * u * (3.0 - 2.0 * u);  // smoothstep: zero lateral slope at both ends
    const Vec2 a = PoseAlongPolyline(from_shape, s).translation();
    const Vec2 b = PoseAlongPolyline(to_shape, s * scale).translation();
    AppendPoints(&out, {(1.0 - w) * a + w * b});
  }
  AppendInterior(&out, to_shape, s1 * scale, len_to);
  AppendPoints(&out, {PoseAlongPolyline(to_shape, len_to).translation()});
  return out;
}

Polyline2 RouteCentreline(const std::vector<std::string>& edges, int first_lane_index, double first_pos_m) {
  if (edges.empty()) throw SimError("ego route is empty");
  const auto all_edges = libsumo::Edge::getIDList();
  for (const auto& e : edges) {
    if (std::find(all_edges.begin(), all_edges.end(), e) == all_edges.end()) {
      throw SimError("ego route edge '" + e + "' is not in the network");
    }
  }
  auto lane_of = [](const std::string& edge, int idx) { return edge + "_" + std::to_string(idx); };
  // Links from `lane` to `edge`, preferring one whose target lane continues
  // to `after` (the edge after that, "" for none).
  auto link_to = [&](const std::string& lane, const std::string& edge, const std::string& after,
                     libsumo::TraCIConnection* out) {
    bool found = false;
    for (const auto& c : libsumo::Lane::getLinks(lane)) {
      if (LaneEdge(c.approachedLane) != edge) continue;
      bool continues = after.empty();
      for (const auto& c2 : libsumo::Lane::getLinks(c.approachedLane)) continues |= LaneEdge(c2.approachedLane) == after;
      if (!found || continues) *out = c;
      found = true;
      if (continues) return true;
    }
    return found;
  };
  const int n0 = libsumo::Edge::getLaneNumber(edges[0]);
  std::string cur;
  if (first_lane_index >= 0 && first_lane_index < n0) {
    cur = lane_of(edges[0], first_lane_index);
  } else {
    cur = lane_of(edges[0], 0);
    if (edges.size() > 1) {
      libsumo::TraCIConnection c;
      for (int k = 0; k < n0; ++k) {
        if (link_to(lane_of(edges[0], k), edges[1], "", &c)) { cur = lane_of(edges[0], k); break; }
      }
    }
  }
  std::vector<Vec2> pts;
  for (size_t i = 0; i < edges.size(); ++i) {
    const std::vector<Vec2> cur_shape = ToVec2(libsumo::Lane::getShape(cur));
    if (i + 1 == edges.size()) {
      AppendPoints(&pts, cur_shape);
      break;
    }
    const std::string after = i + 2 < edges.size() ? edges[i + 2] : "";
    libsumo::TraCIConnection link;
    std::string exit_lane = cur;
    bool found = link_to(cur, edges[i + 1], after, &link);
    if (!found) {
      // The ego must change lanes on this edge: to the nearest lane that
      // continues to the next edge.
      const int nl = libsumo::Edge::getLaneNumber(edges[i]);
      const int ci = LaneIndex(cur);
      int best = -1;
      for (int k = 0; k < nl; ++k) {
        libsumo::TraCIConnection c;
        if (link_to(lane_of(edges[i], k), edges[i + 1], after, &c) && (best < 0 || std::abs(k - ci) < std::abs(best - ci))) {
          best = k;
          link = c;
        }
      }
      found = best >= 0;
      if (found) exit_lane = lane_of(edges[i], best);
    }
    if (!found) {
      throw SimError("ego route is not connected: no connection from edge '" + edges[i] + "' to edge '" + edges[i + 1] + "'");
    }
    if (exit_lane == cur) {
      AppendPoints(&pts, cur_shape);
    } else {
      // A smooth change over kRouteLaneChangeLength_m per lane, starting
      // 10 m into the edge (10 m past the ego's start on the first edge) and
      // done 10 m before its end; compressed on a short edge.
      const double len = ShapeLength(cur_shape);
      const double change = kRouteLaneChangeLength_m * std::abs(LaneIndex(exit_lane) - LaneIndex(cur));
      const double earliest = (i == 0 ? std::max(0.0, first_pos_m) : 0.0) + 10.0;
      double start = std::min(earliest, std::max(0.0, len - 10.0 - change));
      double end = std::min(start + change, std::max(start, len - 2.0));
      if (end - start < 1.0) {  // hardly any room: use what the edge has
        start = std::max(0.0, std::min(start, len - 1.0));
        end = len;
      }
      AppendPoints(&pts, LaneChangeCentreline(cur_shape, ToVec2(libsumo::Lane::getShape(exit_lane)), start, end));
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
