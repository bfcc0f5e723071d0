#include "render/scene.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/log.h"

namespace occloop {
namespace {

constexpr double kFillerMargin_m = 60.0;  // generated buildings/trees reach this far beyond the map
// The materials' colours: the ground's surfaces, the props', the parts of vehicles and people.
constexpr Rgb kAsphalt{72, 72, 76}, kMarking{225, 225, 215}, kSidewalk{168, 162, 150}, kGrass{92, 128, 58},
    kOtherFlat{128, 116, 100};
constexpr Rgb kHedge{42, 104, 40}, kPoleGrey{110, 112, 116}, kConcrete{186, 184, 178}, kConeOrange{240, 110, 20};
constexpr Rgb kGlass{38, 48, 62}, kTyre{24, 24, 24}, kSkin{214, 170, 140};

uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t HashString(uint64_t seed, const std::string& s) {
  uint64_t h = Mix64(seed ^ 0x51ed270b2d7f3c1dULL);
  for (unsigned char c : s) h = Mix64(h ^ c);
  return h;
}

double SignedArea(const std::vector<Vec2>& poly) {
  double a = 0.0;
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

// Drops repeated points (closing point included) so rings are clean.
std::vector<Vec2> CleanRing(const std::vector<Vec2>& in) {
  std::vector<Vec2> out;
  for (const Vec2& p : in) {
    if (!p.allFinite()) continue;
    if (!out.empty() && (out.back() - p).norm() < 1e-6) continue;
    out.push_back(p);
  }
  while (out.size() > 1 && (out.front() - out.back()).norm() < 1e-6) out.pop_back();
  return out;
}

Part Prism(std::vector<Vec2> ring, double z0, double z1, Rgb color, bool convex, bool tinted = false) {
  Part p;
  p.bottom = ring;
  p.top = std::move(ring);
  p.z0 = z0;
  p.z1 = z1;
  p.convex = convex;
  p.color = color;
  p.tinted = tinted;
  return p;
}

std::vector<Vec2> Rect(double x0, double x1, double y0, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

Part BoxPart(double x0, double x1, double y0, double y1, double z0, double z1, Rgb color, bool tinted = false) {
  return Prism(Rect(x0, x1, y0, y1), z0, z1, color, true, tinted);
}

Part Frustum(std::vector<Vec2> bottom, std::vector<Vec2> top, double z0, double z1, Rgb color, bool tinted = false) {
  Part p;
  p.bottom = std::move(bottom);
  p.top = std::move(top);
  p.z0 = z0;
  p.z1 = z1;
  p.color = color;
  p.tinted = tinted;
  return p;
}

std::vector<Vec2> Ngon(double cx, double cy, double rx, double ry, int n) {
  std::vector<Vec2> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * (i + 0.5) / n;
    out.emplace_back(cx + rx * std::cos(a), cy + ry * std::sin(a));
  }
  return out;
}

void AddWheels(std::vector<Part>* parts, double x_front, double x_rear, double half_len, double y_in, double z_top) {
  for (double x : {x_front, x_rear}) {
    parts->push_back(BoxPart(x - half_len, x + half_len, -0.5, -y_in, 0.0, z_top, kTyre));
    parts->push_back(BoxPart(x - half_len, x + half_len, y_in, 0.5, 0.0, z_top, kTyre));
  }
}

// Sutherland-Hodgman: clip `poly` to the half-plane n . p <= d.
std::vector<Vec2> ClipHalfPlane(const std::vector<Vec2>& poly, const Vec2& n, double d) {
  std::vector<Vec2> out;
  for (size_t i = 0, m = poly.size(); i < m; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % m];
    const double da = n.dot(a) - d, db = n.dot(b) - d;
    if (da <= 0) out.push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

// For a convex counter-clockwise polygon, the polygon with every edge moved
// `d` inward; empty when the polygon is not convex or too small.
std::vector<Vec2> InsetConvex(const std::vector<Vec2>& poly, double d) {
  const size_t n = poly.size();
  if (n < 3) return {};
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % n], c = poly[(i + 2) % n];
    const Vec2 u = b - a, v = c - b;
    if (u.x() * v.y() - u.y() * v.x() < 1e-9) return {};
  }
  std::vector<Vec2> out(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec2 p0 = poly[(i + n - 1) % n], p1 = poly[i], p2 = poly[(i + 1) % n];
    const Vec2 d0 = (p1 - p0).normalized(), d1 = (p2 - p1).normalized();
    const Vec2 n0(-d0.y(), d0.x()), n1(-d1.y(), d1.x());
    // Intersect the lines p0 + n0 d + s d0 and p1 + n1 d + t d1.
    const Vec2 a = p0 + n0 * d, b = p1 + n1 * d;
    const double den = d0.x() * d1.y() - d0.y() * d1.x();
    const double s = ((b - a).x() * d1.y() - (b - a).y() * d1.x()) / den;
    out[i] = a + d0 * s;
  }
  if (SignedArea(out) <= 0) return {};
  return out;
}

}  // namespace

// ---------------------------------------------------------------- meshes

std::vector<std::array<int, 3>> TriangulatePolygon(const std::vector<Vec2>& polygon) {
  std::vector<std::array<int, 3>> tris;
  const int n = static_cast<int>(polygon.size());
  if (n < 3) return tris;
  std::vector<int> idx(n);
  for (int i = 0; i < n; ++i) idx[i] = i;
  if (SignedArea(polygon) < 0) std::reverse(idx.begin(), idx.end());
  auto cross = [&](int a, int b, int c) {
    const Vec2 u = polygon[b] - polygon[a], v = polygon[c] - polygon[a];
    return u.x() * v.y() - u.y() * v.x();
  };
  auto inside = [&](int p, int a, int b, int c) {
    return cross(a, b, p) >= -1e-12 && cross(b, c, p) >= -1e-12 && cross(c, a, p) >= -1e-12;
  };
  int guard = 0;
  while (idx.size() > 3 && guard < 10 * n * n) {
    ++guard;
    bool clipped = false;
    const int m = static_cast<int>(idx.size());
    for (int i = 0; i < m; ++i) {
      const int a = idx[(i + m - 1) % m], b = idx[i], c = idx[(i + 1) % m];
      const double cr = cross(a, b, c);
      if (cr <= 1e-12) {
        if (std::abs(cr) <= 1e-12) {  // collinear or repeated: drop the middle point
          idx.erase(idx.begin() + i);
          clipped = true;
          break;
        }
        continue;  // reflex
      }
      bool ear = true;
      for (int q : idx) {
        if (q == a || q == b || q == c) continue;
        if ((polygon[q] - polygon[a]).norm() < 1e-9 || (polygon[q] - polygon[b]).norm() < 1e-9 ||
            (polygon[q] - polygon[c]).norm() < 1e-9) continue;
        if (inside(q, a, b, c)) {
          ear = false;
          break;
        }
      }
      if (!ear) continue;
      tris.push_back({a, b, c});
      idx.erase(idx.begin() + i);
      clipped = true;
      break;
    }
    if (!clipped) {
      // Self-intersecting input: fan the rest so the area is still covered.
      Log().debug("TriangulatePolygon: no ear among {} points; fanning the remainder", idx.size());
      for (size_t i = 1; i + 1 < idx.size(); ++i) tris.push_back({idx[0], idx[i], idx[i + 1]});
      return tris;
    }
  }
  if (idx.size() == 3 && std::abs(cross(idx[0], idx[1], idx[2])) > 1e-12) tris.push_back({idx[0], idx[1], idx[2]});
  return tris;
}

void AppendPart(const Part& part_in, Mesh* mesh) {
  Part part = part_in;
  part.bottom = CleanRing(part.bottom);
  part.top = CleanRing(part.top);
  if (part.bottom.size() < 3 || part.top.size() != part.bottom.size()) return;
  if (SignedArea(part.bottom) < 0) {
    std::reverse(part.bottom.begin(), part.bottom.end());
    std::reverse(part.top.begin(), part.top.end());
  }
  const uint8_t tint = part.tinted ? 255 : 0;
  auto add_vertex = [&](const Vec3& p, const Vec3& n) {
    MeshVertex v;
    for (int k = 0; k < 3; ++k) {
      v.position[k] = static_cast<float>(p[k]);
      v.normal[k] = static_cast<float>(n[k]);
    }
    v.color[0] = part.color[0];
    v.color[1] = part.color[1];
    v.color[2] = part.color[2];
    v.color[3] = tint;
    if (mesh->vertices.empty()) {
      mesh->bounds_min = mesh->bounds_max = p;
    } else {
      mesh->bounds_min = mesh->bounds_min.cwiseMin(p);
      mesh->bounds_max = mesh->bounds_max.cwiseMax(p);
    }
    mesh->vertices.push_back(v);
    return static_cast<uint32_t>(mesh->vertices.size() - 1);
  };
  const size_t n = part.bottom.size();
  // Sides.
  if (part.z1 > part.z0) {
    for (size_t i = 0; i < n; ++i) {
      const size_t j = (i + 1) % n;
      const Vec3 b0(part.bottom[i].x(), part.bottom[i].y(), part.z0), b1(part.bottom[j].x(), part.bottom[j].y(), part.z0);
      const Vec3 t0(part.top[i].x(), part.top[i].y(), part.z1), t1(part.top[j].x(), part.top[j].y(), part.z1);
      Vec3 normal = (b1 - t0).cross(t1 - b0);
      if (normal.norm() < 1e-12) continue;
      normal.normalize();
      const uint32_t i0 = add_vertex(b0, normal), i1 = add_vertex(b1, normal), i2 = add_vertex(t1, normal),
                     i3 = add_vertex(t0, normal);
      if ((b1 - b0).norm() > 1e-9) mesh->indices.insert(mesh->indices.end(), {i0, i1, i2});
      if ((t1 - t0).norm() > 1e-9) mesh->indices.insert(mesh->indices.end(), {i0, i2, i3});
    }
  }
  // Caps.
  auto cap = [&](const std::vector<Vec2>& ring, double z, bool up) {
    std::vector<std::array<int, 3>> tris;
    if (part.convex) {
      for (size_t i = 1; i + 1 < ring.size(); ++i) tris.push_back({0, static_cast<int>(i), static_cast<int>(i + 1)});
    } else {
      tris = TriangulatePolygon(ring);
    }
    if (tris.empty()) return;
    const Vec3 normal(0, 0, up ? 1 : -1);
    const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
    for (const Vec2& p : ring) add_vertex(Vec3(p.x(), p.y(), z), normal);
    for (const auto& t : tris) {
      if (up) {
        mesh->indices.insert(mesh->indices.end(), {base + t[0], base + t[1], base + t[2]});
      } else {
        mesh->indices.insert(mesh->indices.end(), {base + t[0], base + t[2], base + t[1]});
      }
    }
  };
  if (std::abs(SignedArea(part.top)) > 1e-9) cap(part.top, part.z1, true);
  if (part.z0 > 1e-3 && part.z1 > part.z0) cap(part.bottom, part.z0, false);
}

Mesh MeshFromParts(const std::vector<Part>& parts) {
  Mesh m;
  for (const Part& p : parts) AppendPart(p, &m);
  return m;
}

// ---------------------------------------------------------------- instances

Eigen::Matrix4f Instance::M_SU() const {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  const double c = std::cos(box_S.yaw), s = std::sin(box_S.yaw);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  M.block<3, 3>(0, 0) = R * Eigen::Vector3d(box_S.length, box_S.width, box_S.height).asDiagonal();
  M.block<3, 1>(0, 3) = Vec3(box_S.center.x(), box_S.center.y(), box_S.center.z() - 0.5 * box_S.height);
  return M.cast<float>();
}

std::vector<Part> Instance::PartsInScene() const {
  std::vector<Part> out = templ->parts;
  const double c = std::cos(box_S.yaw), s = std::sin(box_S.yaw);
  const double z_base = box_S.center.z() - 0.5 * box_S.height;
  auto map = [&](Vec2* p) {
    const double x = p->x() * box_S.length, y = p->y() * box_S.width;
    *p = Vec2(box_S.center.x() + c * x - s * y, box_S.center.y() + s * x + c * y);
  };
  for (Part& p : out) {
    for (Vec2& v : p.bottom) map(&v);
    for (Vec2& v : p.top) map(&v);
    p.z0 = z_base + p.z0 * box_S.height;
    p.z1 = z_base + p.z1 * box_S.height;
    if (p.tinted) p.color = color;
  }
  return out;
}

Rgb InstanceColor(uint64_t seed, const std::string& id, Occ3dClass cls) {
  static const Rgb kPaints[] = {{200, 30, 30},  {30, 60, 170},  {230, 230, 230}, {30, 30, 30},  {150, 150, 155},
                                {90, 20, 30},   {20, 100, 60},  {230, 180, 30},  {90, 140, 200}, {120, 80, 50},
                                {190, 190, 200}, {60, 60, 70}};
  static const Rgb kClothes[] = {{40, 50, 120}, {150, 30, 40}, {50, 50, 50}, {200, 180, 120}, {30, 110, 80}, {220, 220, 220}};
  const uint64_t h = HashString(seed, id);
  if (cls == Occ3dClass::kPedestrian) return kClothes[h % (sizeof(kClothes) / sizeof(kClothes[0]))];
  if (cls == Occ3dClass::kConstructionVehicle) return Rgb{static_cast<uint8_t>(225 + h % 20), static_cast<uint8_t>(170 + (h >> 8) % 30), 20};
  return kPaints[h % (sizeof(kPaints) / sizeof(kPaints[0]))];
}

void RenderScene::BuildTemplates() {
  auto add = [&](const std::string& name, Occ3dClass cls, std::vector<Part> parts) {
    auto t = std::make_unique<InstanceTemplate>();
    t->name = name;
    t->cls = cls;
    t->parts = std::move(parts);
    t->mesh = MeshFromParts(t->parts);
    const InstanceTemplate* raw = t.get();
    templates_.push_back(std::move(t));
    return raw;
  };
  std::vector<Part> p;
  // Car: wheels, body, tapered glass cabin, roof.
  p.clear();
  AddWheels(&p, 0.31, -0.31, 0.1, 0.36, 0.22);
  p.push_back(BoxPart(-0.5, 0.5, -0.5, 0.5, 0.14, 0.52, {}, true));
  p.push_back(Frustum(Rect(-0.36, 0.24, -0.46, 0.46), Rect(-0.30, 0.04, -0.40, 0.40), 0.52, 0.90, kGlass));
  p.push_back(BoxPart(-0.30, 0.04, -0.40, 0.40, 0.90, 1.0, {}, true));
  template_by_class_[Occ3dClass::kCar] = add("car", Occ3dClass::kCar, p);
  // Truck: cab with windscreen, cargo box.
  p.clear();
  AddWheels(&p, 0.36, -0.30, 0.06, 0.38, 0.18);
  p.push_back(BoxPart(-0.5, 0.5, -0.46, 0.46, 0.12, 0.22, kTyre));
  p.push_back(BoxPart(0.26, 0.5, -0.5, 0.5, 0.22, 0.62, {}, true));
  p.push_back(Frustum(Rect(0.26, 0.5, -0.5, 0.5), Rect(0.26, 0.46, -0.48, 0.48), 0.62, 0.86, kGlass));
  p.push_back(BoxPart(-0.5, 0.22, -0.5, 0.5, 0.22, 1.0, {205, 205, 200}));
  template_by_class_[Occ3dClass::kTruck] = add("truck", Occ3dClass::kTruck, p);
  // Bus: lower body, window band, roof.
  p.clear();
  AddWheels(&p, 0.32, -0.28, 0.05, 0.40, 0.16);
  p.push_back(BoxPart(-0.5, 0.5, -0.5, 0.5, 0.10, 0.52, {}, true));
  p.push_back(BoxPart(-0.5, 0.5, -0.5, 0.5, 0.52, 0.86, kGlass));
  p.push_back(BoxPart(-0.5, 0.5, -0.5, 0.5, 0.86, 1.0, {}, true));
  template_by_class_[Occ3dClass::kBus] = add("bus", Occ3dClass::kBus, p);
  // Trailer: a box on rear wheels with a tow bar.
  p.clear();
  AddWheels(&p, -0.22, -0.36, 0.05, 0.38, 0.22);
  p.push_back(BoxPart(-0.5, 0.42, -0.5, 0.5, 0.24, 1.0, {}, true));
  p.push_back(BoxPart(0.42, 0.5, -0.06, 0.06, 0.22, 0.30, kTyre));
  template_by_class_[Occ3dClass::kTrailer] = add("trailer", Occ3dClass::kTrailer, p);
  // Construction vehicle: tracks, body, cab, raised boom.
  p.clear();
  p.push_back(BoxPart(-0.5, 0.2, -0.5, -0.28, 0.0, 0.25, kTyre));
  p.push_back(BoxPart(-0.5, 0.2, 0.28, 0.5, 0.0, 0.25, kTyre));
  p.push_back(BoxPart(-0.5, 0.2, -0.45, 0.45, 0.25, 0.55, {}, true));
  p.push_back(BoxPart(-0.25, 0.1, -0.4, 0.2, 0.55, 1.0, kGlass));
  p.push_back(Frustum(Rect(0.2, 0.5, -0.1, 0.1), Rect(0.2, 0.42, -0.08, 0.08), 0.35, 0.5, {}, true));
  p.push_back(BoxPart(0.1, 0.2, -0.1, 0.1, 0.35, 0.85, {}, true));
  template_by_class_[Occ3dClass::kConstructionVehicle] = add("construction_vehicle", Occ3dClass::kConstructionVehicle, p);
  // Motorcycle: two wheels, tank/seat, rider.
  p.clear();
  p.push_back(BoxPart(0.28, 0.5, -0.12, 0.12, 0.0, 0.36, kTyre));
  p.push_back(BoxPart(-0.5, -0.28, -0.12, 0.12, 0.0, 0.36, kTyre));
  p.push_back(BoxPart(-0.32, 0.32, -0.2, 0.2, 0.28, 0.52, {}, true));
  p.push_back(BoxPart(-0.2, 0.05, -0.42, 0.42, 0.52, 0.86, {50, 50, 55}));
  p.push_back(BoxPart(-0.12, 0.05, -0.18, 0.18, 0.86, 1.0, {20, 20, 20}));
  template_by_class_[Occ3dClass::kMotorcycle] = add("motorcycle", Occ3dClass::kMotorcycle, p);
  // Bicycle: thin wheels, frame, rider.
  p.clear();
  p.push_back(BoxPart(0.22, 0.5, -0.08, 0.08, 0.0, 0.4, kTyre));
  p.push_back(BoxPart(-0.5, -0.22, -0.08, 0.08, 0.0, 0.4, kTyre));
  p.push_back(BoxPart(-0.3, 0.3, -0.1, 0.1, 0.32, 0.45, {}, true));
  p.push_back(BoxPart(-0.2, 0.04, -0.45, 0.45, 0.45, 0.82, {}, true));
  p.push_back(BoxPart(-0.12, 0.04, -0.2, 0.2, 0.84, 1.0, kSkin));
  template_by_class_[Occ3dClass::kBicycle] = add("bicycle", Occ3dClass::kBicycle, p);
  // Pedestrian: legs, torso, arms, head.
  p.clear();
  p.push_back(BoxPart(-0.2, 0.2, -0.36, -0.04, 0.0, 0.47, {40, 40, 60}));
  p.push_back(BoxPart(-0.2, 0.2, 0.04, 0.36, 0.0, 0.47, {40, 40, 60}));
  p.push_back(BoxPart(-0.3, 0.3, -0.38, 0.38, 0.47, 0.82, {}, true));
  p.push_back(BoxPart(-0.16, 0.16, -0.5, -0.38, 0.5, 0.8, {}, true));
  p.push_back(BoxPart(-0.16, 0.16, 0.38, 0.5, 0.5, 0.8, {}, true));
  p.push_back(Prism(Ngon(0, 0, 0.3, 0.22, 8), 0.84, 1.0, kSkin, true));
  template_by_class_[Occ3dClass::kPedestrian] = add("pedestrian", Occ3dClass::kPedestrian, p);
  // Barrier: a jersey barrier (tapered), with a stripe.
  p.clear();
  p.push_back(Frustum(Rect(-0.5, 0.5, -0.5, 0.5), Rect(-0.5, 0.5, -0.22, 0.22), 0.0, 0.7, kConcrete));
  p.push_back(BoxPart(-0.5, 0.5, -0.22, 0.22, 0.7, 1.0, {200, 40, 30}));
  template_by_class_[Occ3dClass::kBarrier] = add("barrier", Occ3dClass::kBarrier, p);
  // Traffic cone: square base, orange cone with a white band.
  p.clear();
  p.push_back(BoxPart(-0.5, 0.5, -0.5, 0.5, 0.0, 0.06, {30, 30, 30}));
  p.push_back(Frustum(Ngon(0, 0, 0.4, 0.4, 8), Ngon(0, 0, 0.28, 0.28, 8), 0.06, 0.45, kConeOrange));
  p.push_back(Frustum(Ngon(0, 0, 0.28, 0.28, 8), Ngon(0, 0, 0.22, 0.22, 8), 0.45, 0.6, {240, 240, 240}));
  p.push_back(Frustum(Ngon(0, 0, 0.22, 0.22, 8), Ngon(0, 0, 0.06, 0.06, 8), 0.6, 1.0, kConeOrange));
  template_by_class_[Occ3dClass::kTrafficCone] = add("traffic_cone", Occ3dClass::kTrafficCone, p);
  // Anything else: a plain box.
  p.clear();
  p.push_back(BoxPart(-0.5, 0.5, -0.5, 0.5, 0.0, 1.0, {}, true));
  template_by_class_[Occ3dClass::kOthers] = add("others", Occ3dClass::kOthers, p);
  // Traffic light: pole, housing, lamp lit in the signal colour (+x faces traffic).
  p.clear();
  p.push_back(Prism(Ngon(-0.2, 0, 0.16, 0.16, 8), 0.0, 0.78, kPoleGrey, true));
  p.push_back(BoxPart(-0.5, 0.3, -0.5, 0.5, 0.78, 1.0, {30, 32, 30}));
  p.push_back(BoxPart(0.3, 0.5, -0.3, 0.3, 0.84, 0.94, {}, true));
  traffic_light_ = add("traffic_light", Occ3dClass::kManmade, p);
}

const InstanceTemplate& RenderScene::TemplateFor(Occ3dClass cls) const {
  auto it = template_by_class_.find(cls);
  if (it == template_by_class_.end()) it = template_by_class_.find(Occ3dClass::kOthers);
  return *it->second;
}

Instance RenderScene::MakeInstance(const std::string& id, Occ3dClass cls, const Box& box_W) const {
  Instance inst;
  inst.id = id;
  inst.cls = cls;
  inst.templ = &TemplateFor(cls);
  inst.box_S = box_W;
  inst.box_S.center.x() -= origin_W_.x();
  inst.box_S.center.y() -= origin_W_.y();
  inst.box_S.length = std::max(inst.box_S.length, 0.05);
  inst.box_S.width = std::max(inst.box_S.width, 0.05);
  inst.box_S.height = std::max(inst.box_S.height, 0.05);
  inst.color = InstanceColor(config_.seed, id, cls);
  return inst;
}

// ---------------------------------------------------------------- static layers

namespace {

using PartsByClass = std::map<Occ3dClass, std::vector<Part>>;

/// The world-frame bounding box of the map's area polygons.
struct AreaBounds {
  double x0, y0, x1, y1;
};

/// @throws std::invalid_argument when no area has a polygon point.
AreaBounds MapAreaBounds(const StaticMap& map) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const MapArea& a : map.areas()) {
    for (const Vec2& p : a.polygon_W) {
      x0 = std::min(x0, p.x()); y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x()); y1 = std::max(y1, p.y());
    }
  }
  if (!std::isfinite(x0)) throw std::invalid_argument("RenderScene: the static map has no area with a polygon");
  return {x0, y0, x1, y1};
}

/// Dashed markings along the long edges of a lane (CCW ring), just inside it.
void AddLaneMarkings(const std::vector<Vec2>& poly, std::vector<Part>* out) {
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const Vec2 p = poly[i], q = poly[(i + 1) % n];
    const double len = (q - p).norm();
    if (len < 2.0) continue;
    const Vec2 d = (q - p) / len;
    const Vec2 inward(-d.y(), d.x());  // CCW ring: interior on the left
    for (double s = 0.5; s + 0.5 < len; s += 9.0) {
      const double e = std::min(len - 0.5, s + 3.0);
      const Vec2 a0 = p + d * s + inward * 0.05, a1 = p + d * e + inward * 0.05;
      const Vec2 b0 = a0 + inward * 0.12, b1 = a1 + inward * 0.12;
      out->push_back(Prism({a0, a1, b1, b0}, 0.01, 0.01, kMarking, true));
    }
  }
}

/// Zebra stripes of a crossing, across its longest edge's direction.
void AddZebraStripes(const std::vector<Vec2>& poly, std::vector<Part>* out) {
  size_t best = 0;
  double best_len = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const double len = (poly[(i + 1) % poly.size()] - poly[i]).norm();
    if (len > best_len) { best_len = len; best = i; }
  }
  const Vec2 dir = (poly[(best + 1) % poly.size()] - poly[best]).normalized();
  double s_min = std::numeric_limits<double>::infinity(), s_max = -s_min;
  for (const Vec2& p : poly) { s_min = std::min(s_min, dir.dot(p)); s_max = std::max(s_max, dir.dot(p)); }
  for (double s = s_min + 0.25; s + 0.5 <= s_max; s += 1.0) {
    std::vector<Vec2> stripe = ClipHalfPlane(poly, dir, s + 0.5);
    stripe = ClipHalfPlane(stripe, -dir, -s);
    if (stripe.size() >= 3) out->push_back(Prism(stripe, 0.01, 0.01, kMarking, false));
  }
}

/// The parts of one map area (its scene-frame CCW ring `poly`; `h` the hash
/// of its id, for the facade colour).
void AddAreaParts(const MapArea& a, const std::vector<Vec2>& poly, uint64_t h, const SceneConfig& config, PartsByClass* parts) {
  switch (a.kind) {
    case MapAreaKind::kLane:
    case MapAreaKind::kJunction:
      (*parts)[Occ3dClass::kDriveableSurface].push_back(Prism(poly, 0.0, 0.0, kAsphalt, false));
      if (a.kind == MapAreaKind::kLane) AddLaneMarkings(poly, &(*parts)[Occ3dClass::kDriveableSurface]);
      break;
    case MapAreaKind::kCrossing:
      (*parts)[Occ3dClass::kDriveableSurface].push_back(Prism(poly, 0.003, 0.003, kAsphalt, false));
      AddZebraStripes(poly, &(*parts)[Occ3dClass::kDriveableSurface]);
      break;
    case MapAreaKind::kSidewalk: {
      // A chamfered kerb (3 cm) where the polygon is convex, a vertical one otherwise.
      std::vector<Vec2> top = InsetConvex(poly, 0.03);
      if (top.empty()) {
        (*parts)[Occ3dClass::kSidewalk].push_back(Prism(poly, 0.0, config.sidewalk_height_m, kSidewalk, false));
      } else {
        (*parts)[Occ3dClass::kSidewalk].push_back(Frustum(poly, top, 0.0, config.sidewalk_height_m, kSidewalk));
      }
      break;
    }
    case MapAreaKind::kOtherFlat:
      (*parts)[Occ3dClass::kOtherFlat].push_back(Prism(poly, 0.0, 0.08, kOtherFlat, false));
      break;
    case MapAreaKind::kTerrain:
      (*parts)[Occ3dClass::kTerrain].push_back(Prism(poly, -0.01, -0.01, kGrass, false));
      break;
    case MapAreaKind::kBuilding: {
      const double height = a.height_m > 0 ? a.height_m : config.default_building_height_m;
      const uint8_t base = static_cast<uint8_t>(150 + h % 70);
      const Rgb facade{base, static_cast<uint8_t>(base - 10 - (h >> 8) % 30), static_cast<uint8_t>(base - 25 - (h >> 16) % 40)};
      (*parts)[Occ3dClass::kManmade].push_back(Prism(poly, 0.0, height, facade, false));
      break;
    }
    case MapAreaKind::kVegetation: {
      const double height = a.height_m > 0 ? a.height_m : config.default_vegetation_height_m;
      (*parts)[Occ3dClass::kVegetation].push_back(Prism(poly, 0.0, height, kHedge, false));
      break;
    }
  }
}

/// Street lamps (manmade poles) every spacing_m along a sidewalk's ring
/// `poly` (scene frame), from an offset drawn from `h`: placed
/// deterministically, 0.45 m inside, wherever the lamp and 0.3 m either side
/// of it are on the sidewalk and off the road. Adds the manmade class to
/// `parts` only with a lamp.
void AddStreetLamps(const std::vector<Vec2>& poly, uint64_t h, double spacing_m, const StaticMap& map, const Vec2& origin_W,
                    PartsByClass* parts) {
  double next = static_cast<double>(h % 1000) / 1000.0 * spacing_m;
  double s_acc = 0.0;
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const Vec2 p = poly[i], q = poly[(i + 1) % n];
    const double len = (q - p).norm();
    if (len < 1e-6) continue;
    const Vec2 d = (q - p) / len, inward(-d.y(), d.x());
    while (next < s_acc + len) {
      const Vec2 c = p + d * (next - s_acc) + inward * 0.45;
      next += spacing_m;
      if (!PointInPolygon(poly, c) || map.IsDrivable(c + origin_W) ||
          !PointInPolygon(poly, c + inward * 0.3) || !PointInPolygon(poly, c - inward * 0.3)) continue;
      (*parts)[Occ3dClass::kManmade].push_back(Prism(Ngon(c.x(), c.y(), 0.09, 0.09, 6), 0.0, 6.0, kPoleGrey, true));
      (*parts)[Occ3dClass::kManmade].push_back(Prism(Ngon(c.x(), c.y(), 0.25, 0.25, 6), 6.0, 6.2, {200, 200, 190}, true));
    }
    s_acc += len;
  }
}

}  // namespace

void RenderScene::BuildStatic(const StaticMap& map) {
  PartsByClass parts;
  const AreaBounds b = MapAreaBounds(map);
  const double x0 = b.x0, y0 = b.y0, x1 = b.x1, y1 = b.y1;
  origin_W_ = Vec2(10.0 * std::round(0.05 * (x0 + x1)), 10.0 * std::round(0.05 * (y0 + y1)));
  auto to_scene = [&](const std::vector<Vec2>& poly) {
    std::vector<Vec2> out;
    out.reserve(poly.size());
    for (const Vec2& p : poly) out.push_back(p - origin_W_);
    return CleanRing(out);
  };
  // Terrain ground plane under everything.
  const double m = config_.terrain_margin_m;
  parts[Occ3dClass::kTerrain].push_back(
      Prism(Rect(x0 - m - origin_W_.x(), x1 + m - origin_W_.x(), y0 - m - origin_W_.y(), y1 + m - origin_W_.y()),
            -0.03, -0.03, kGrass, true));
  for (const MapArea& a : map.areas()) {
    std::vector<Vec2> poly = to_scene(a.polygon_W);
    if (poly.size() < 3 || std::abs(SignedArea(poly)) < 1e-6) continue;
    if (SignedArea(poly) < 0) std::reverse(poly.begin(), poly.end());
    const uint64_t h = HashString(config_.seed, a.id);
    AddAreaParts(a, poly, h, config_, &parts);
    if (a.kind == MapAreaKind::kSidewalk && config_.pole_spacing_m > 0) {
      AddStreetLamps(poly, h, config_.pole_spacing_m, map, origin_W_, &parts);
    }
  }
  GenerateFiller(map, x0 - kFillerMargin_m, y0 - kFillerMargin_m, x1 + kFillerMargin_m, y1 + kFillerMargin_m, &parts);
  static_layers_.clear();
  for (auto& [cls, ps] : parts) {
    ClassLayer layer;
    layer.cls = cls;
    layer.parts = std::move(ps);
    layer.mesh = MeshFromParts(layer.parts);
    static_layers_.push_back(std::move(layer));
  }
  // Props: static instances.
  for (const StaticObstacle& prop : map.props()) instances_.push_back(MakeInstance("prop:" + prop.id, prop.cls, prop.box_W));
  num_props_ = instances_.size();
  if (!map.route_W().empty()) {
    std::vector<Vec2> pts;
    for (const Vec2& p : map.route_W().points()) pts.push_back(p - origin_W_);
    route_.emplace_back(pts);
  }
}

void RenderScene::GenerateFiller(const StaticMap& map, double x0, double y0, double x1, double y1,
                                 std::map<Occ3dClass, std::vector<Part>>* parts) const {
  bool has_building = false, has_vegetation = false;
  std::vector<const MapArea*> sidewalks;
  for (const MapArea& a : map.areas()) {
    has_building |= a.kind == MapAreaKind::kBuilding;
    has_vegetation |= a.kind == MapAreaKind::kVegetation;
    if (a.kind == MapAreaKind::kSidewalk || a.kind == MapAreaKind::kCrossing) sidewalks.push_back(&a);
  }
  // Clear of roads and sidewalks within `clearance` of the footprint (world frame).
  auto clear_of_roads = [&](double cx, double cy, double hx, double hy, double clearance) {
    // Samples at most 1 m apart, the band's outer edges included.
    const int nx = static_cast<int>(std::ceil(2.0 * (hx + clearance))), ny = static_cast<int>(std::ceil(2.0 * (hy + clearance)));
    for (int i = 0; i <= nx; ++i) {
      for (int j = 0; j <= ny; ++j) {
        const Vec2 p(cx - hx - clearance + 2.0 * (hx + clearance) * i / nx, cy - hy - clearance + 2.0 * (hy + clearance) * j / ny);
        if (map.IsDrivable(p)) return false;
        for (const MapArea* a : sidewalks) if (PointInPolygon(a->polygon_W, p)) return false;
      }
    }
    return true;
  };
  std::vector<std::array<double, 4>> buildings;  // cx, cy, hx, hy (world)
  const double bp = config_.generated_building_pitch_m;
  if (!has_building && bp > 0) {
    for (double cx = std::floor(x0 / bp) * bp + 0.5 * bp; cx < x1; cx += bp) {
      for (double cy = std::floor(y0 / bp) * bp + 0.5 * bp; cy < y1; cy += bp) {
        const uint64_t h = Mix64(config_.seed ^ Mix64(static_cast<uint64_t>(std::llround(cx * 10)) * 1000003ULL +
                                                      static_cast<uint64_t>(std::llround(cy * 10))));
        const double hx = 0.5 * bp * (0.55 + 0.3 * ((h & 0xff) / 255.0));
        const double hy = 0.5 * bp * (0.55 + 0.3 * (((h >> 8) & 0xff) / 255.0));
        if (!clear_of_roads(cx, cy, hx, hy, config_.building_clearance_m)) continue;
        const double height = 6.0 + 14.0 * (((h >> 16) & 0xff) / 255.0);
        const uint8_t base = static_cast<uint8_t>(140 + (h >> 24) % 80);
        const Rgb facade{base, static_cast<uint8_t>(base - 8 - (h >> 32) % 30), static_cast<uint8_t>(base - 20 - (h >> 40) % 40)};
        (*parts)[Occ3dClass::kManmade].push_back(
            Prism(Rect(cx - hx - origin_W_.x(), cx + hx - origin_W_.x(), cy - hy - origin_W_.y(), cy + hy - origin_W_.y()),
                  0.0, height, facade, true));
        buildings.push_back({cx, cy, hx, hy});
      }
    }
  }
  const double tp = config_.generated_tree_pitch_m;
  if (!has_vegetation && tp > 0) {
    for (double gx = std::floor(x0 / tp) * tp; gx < x1; gx += tp) {
      for (double gy = std::floor(y0 / tp) * tp; gy < y1; gy += tp) {
        const uint64_t h = Mix64(config_.seed ^ 0x7ee5ULL ^ Mix64(static_cast<uint64_t>(std::llround(gx * 10)) * 999983ULL +
                                                                   static_cast<uint64_t>(std::llround(gy * 10))));
        if (h % 3 == 0) continue;  // leave gaps
        const double cx = gx + tp * ((h >> 8) & 0xff) / 255.0, cy = gy + tp * ((h >> 16) & 0xff) / 255.0;
        const double r = 1.6 + 1.4 * ((h >> 24) & 0xff) / 255.0;
        bool in_building = false;
        for (const auto& b : buildings) {
          in_building |= std::abs(cx - b[0]) < b[2] + r + 0.5 && std::abs(cy - b[1]) < b[3] + r + 0.5;
        }
        if (in_building || !clear_of_roads(cx, cy, r, r, config_.tree_clearance_m)) continue;
        const double sx = cx - origin_W_.x(), sy = cy - origin_W_.y();
        const double trunk_h = 1.8 + 1.2 * ((h >> 32) & 0xff) / 255.0, crown_h = 2.5 + 3.0 * ((h >> 40) & 0xff) / 255.0;
        const Rgb bark{96, 72, 50};
        const Rgb leaf{static_cast<uint8_t>(40 + (h >> 48) % 30), static_cast<uint8_t>(100 + (h >> 52) % 50), 40};
        auto& veg = (*parts)[Occ3dClass::kVegetation];
        veg.push_back(Prism(Ngon(sx, sy, 0.18, 0.18, 6), 0.0, trunk_h, bark, true));
        veg.push_back(Frustum(Ngon(sx, sy, 0.6 * r, 0.6 * r, 8), Ngon(sx, sy, r, r, 8), trunk_h, trunk_h + 0.35 * crown_h, leaf));
        veg.push_back(Frustum(Ngon(sx, sy, r, r, 8), Ngon(sx, sy, 0.25 * r, 0.25 * r, 8), trunk_h + 0.35 * crown_h,
                              trunk_h + crown_h, leaf));
      }
    }
  }
}

RenderScene::RenderScene(const StaticMap& map, const SceneConfig& config) : config_(config), map_(&map) {
  static std::atomic<uint64_t> next_version{1};
  static_version_ = next_version++;
  BuildTemplates();
  BuildStatic(map);
}

RenderScene::UpdateStats RenderScene::Update(const WorldState& state) {
  UpdateStats stats;
  X_SE_ = Pose2(state.ego.X_WE.x - origin_W_.x(), state.ego.X_WE.y - origin_W_.y(), state.ego.X_WE.yaw);
  std::map<std::string, size_t> old_index;
  for (size_t i = num_props_; i < instances_.size(); ++i) old_index[instances_[i].id] = i;
  std::vector<Instance> next;
  next.reserve(num_props_ + state.agents.size() + state.signals.size());
  for (size_t i = 0; i < num_props_; ++i) next.push_back(std::move(instances_[i]));
  std::vector<Instance> dynamic;
  auto place = [&](const std::string& id, Occ3dClass cls, const Box& box_W, const Rgb* color) {
    auto it = old_index.find(id);
    if (it != old_index.end() && instances_[it->second].cls == cls) {
      Instance inst = std::move(instances_[it->second]);
      old_index.erase(it);
      Box b = box_W;
      b.center.x() -= origin_W_.x();
      b.center.y() -= origin_W_.y();
      b.length = std::max(b.length, 0.05);
      b.width = std::max(b.width, 0.05);
      b.height = std::max(b.height, 0.05);
      const bool same = b.center == inst.box_S.center && b.yaw == inst.box_S.yaw && b.length == inst.box_S.length &&
                        b.width == inst.box_S.width && b.height == inst.box_S.height;
      if (same) {
        ++stats.unchanged;
      } else {
        inst.box_S = b;
        ++stats.moved;
      }
      if (color) inst.color = *color;
      dynamic.push_back(std::move(inst));
    } else {
      Instance inst = MakeInstance(id, cls, box_W);
      if (color) inst.color = *color;
      ++stats.added;
      dynamic.push_back(std::move(inst));
    }
  };
  for (const AgentState& a : state.agents) place(a.id, a.cls, a.box_W, nullptr);
  // Traffic lights beside the drivable area at the stop line, facing the ego.
  if (!route_.empty() && map_ != nullptr) {
    const Polyline2& route = route_.front();
    const Vec2 p_ego(X_SE_.x, X_SE_.y);
    const double s_ego = route.Project(p_ego).s_m;
    std::map<std::string, bool> done;
    for (const SignalState& sig : state.signals) {
      if (done[sig.tls_id]) continue;
      done[sig.tls_id] = true;
      const double s = s_ego + sig.distance_m;
      if (s > route.length_m()) continue;
      const Vec2 p = route.PointAt(s);
      const double heading = route.HeadingAt(s);
      const Vec2 right(std::sin(heading), -std::cos(heading));
      double d = 1.0;
      while (d < 20.0 && map_->IsDrivable(p + right * d + origin_W_)) d += 0.5;
      const Vec2 c = p + right * (d + 0.7) + origin_W_;
      Box box;
      box.center = Vec3(c.x(), c.y(), 2.25);
      box.yaw = WrapAngle(heading + kPi);
      box.length = 0.6;
      box.width = 0.5;
      box.height = 4.5;
      Rgb lamp{40, 220, 60};
      if (sig.IsRed()) lamp = Rgb{235, 30, 25};
      else if (sig.state == 'y' || sig.state == 'Y') lamp = Rgb{245, 190, 20};
      else if (sig.state == 'o' || sig.state == 'O') lamp = Rgb{60, 60, 60};
      const std::string id = "tls:" + sig.tls_id;
      auto it = old_index.find(id);
      if (it == old_index.end()) {
        Instance inst = MakeInstance(id, Occ3dClass::kManmade, box);
        inst.templ = traffic_light_;
        inst.color = lamp;
        ++stats.added;
        dynamic.push_back(std::move(inst));
      } else {
        place(id, Occ3dClass::kManmade, box, &lamp);
      }
    }
  }
  stats.removed = static_cast<int>(old_index.size());
  std::sort(dynamic.begin(), dynamic.end(), [](const Instance& a, const Instance& b) { return a.id < b.id; });
  for (Instance& d : dynamic) next.push_back(std::move(d));
  instances_ = std::move(next);
  return stats;
}

}  // namespace occloop
