// Small helpers on the route centreline shared by the IDM planner and the
// fallback planner (internal to planner/).
#pragma once

#include "core/geometry.h"

namespace occloop::route {

/// Point at arc length s, extended straight past both ends along the end headings.
inline Vec2 PointAt(const Polyline2& route, double s_m) {
  if (s_m > route.length_m()) {
    const double h = route.HeadingAt(route.length_m());
    return route.PointAt(route.length_m()) + (s_m - route.length_m()) * Vec2(std::cos(h), std::sin(h));
  }
  if (s_m < 0.0) {
    const double h = route.HeadingAt(0.0);
    return route.PointAt(0.0) + s_m * Vec2(std::cos(h), std::sin(h));
  }
  return route.PointAt(s_m);
}

/// Projection that also covers the straight extensions past both ends.
inline Polyline2::Projection Project(const Polyline2& route, const Vec2& p, double hint_s_m = -1.0,
                                     double window_m = 50.0) {
  Polyline2::Projection pr = route.Project(p, hint_s_m, window_m);
  const double len = route.length_m();
  const double edge_s = pr.s_m >= len - 1e-9 ? len : (pr.s_m <= 1e-9 ? 0.0 : -1.0);
  if (edge_s >= 0.0) {
    const double h = route.HeadingAt(edge_s);
    const Vec2 t(std::cos(h), std::sin(h));
    const Vec2 d = p - route.PointAt(edge_s);
    const double along = d.dot(t);
    if ((edge_s == len && along > 0.0) || (edge_s == 0.0 && along < 0.0)) {
      pr.s_m = edge_s + along;
      pr.lateral_m = t.x() * d.y() - t.y() * d.x();
      pr.point = route.PointAt(edge_s) + along * t;
    }
  }
  return pr;
}

}  // namespace occloop::route
