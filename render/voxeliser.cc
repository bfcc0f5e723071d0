#include "render/voxeliser.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <mutex>
#include <thread>

namespace occloop {
namespace {

bool IsGroundClass(Occ3dClass c) {
  return c == Occ3dClass::kDriveableSurface || c == Occ3dClass::kSidewalk || c == Occ3dClass::kOtherFlat ||
         c == Occ3dClass::kTerrain;
}

double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

std::vector<Vec2> ConvexHull(std::vector<Vec2> pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (pts.size() < 3) return pts;
  std::vector<Vec2> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// Cells (in grid units: cell (i, j) spans [i, i+1) x [j, j+1)) that a
// polygon overlaps: cells whose centre is inside (even-odd) plus every cell an
// edge passes through. Writes 1 into `bitmap` over [i0, i1] x [j0, j1].
struct CellRaster {
  int i0 = 0, j0 = 0, i1 = -1, j1 = -1;
  std::vector<uint8_t> bits;
  bool empty() const { return i1 < i0 || j1 < j0; }
  uint8_t& at(int i, int j) { return bits[static_cast<size_t>(j - j0) * (i1 - i0 + 1) + (i - i0)]; }
};

void MarkSegment(const Vec2& a_in, const Vec2& b_in, CellRaster* r) {
  // Clip the segment to the raster rectangle (Liang-Barsky) so long edges far
  // outside the grid cost nothing.
  const double xmin = r->i0, xmax = r->i1 + 1.0, ymin = r->j0, ymax = r->j1 + 1.0;
  double t0 = 0.0, t1 = 1.0;
  const Vec2 d = b_in - a_in;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a_in.x() - xmin, xmax - a_in.x(), a_in.y() - ymin, ymax - a_in.y()};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0) {
      if (q[k] < 0) return;
    } else {
      const double t = q[k] / p[k];
      if (p[k] < 0) t0 = std::max(t0, t); else t1 = std::min(t1, t);
    }
  }
  if (t0 > t1) return;
  const Vec2 a = a_in + d * t0, b = a_in + d * t1;
  int i = static_cast<int>(std::floor(a.x())), j = static_cast<int>(std::floor(a.y()));
  const int ie = static_cast<int>(std::floor(b.x())), je = static_cast<int>(std::floor(b.y()));
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const int si = dx > 0 ? 1 : -1, sj = dy > 0 ? 1 : -1;
  const double tdx = dx != 0 ? std::abs(1.0 / dx) : 1e300, tdy = dy != 0 ? std::abs(1.0 / dy) : 1e300;
  double tx = dx != 0 ? ((si > 0 ? (i + 1 - a.x()) : (a.x() - i)) * tdx) : 1e300;
  double ty = dy != 0 ? ((sj > 0 ? (j + 1 - a.y()) : (a.y() - j)) * tdy) : 1e300;
  for (int guard = 0; guard < 100000; ++guard) {
    if (i >= r->i0 && i <= r->i1 && j >= r->j0 && j <= r->j1) r->at(i, j) = 1;
    if (i == ie && j == je) break;
    if (tx < ty) {
      if (tx > 1.0) break;
      i += si;
      tx += tdx;
    } else {
      if (ty > 1.0) break;
      j += sj;
      ty += tdy;
    }
  }
}

// poly in grid units; the raster is clamped to [0, nx) x [0, ny).
bool RasterisePolygon(const std::vector<Vec2>& poly, int nx, int ny, CellRaster* r) {
  if (poly.size() < 2) return false;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Vec2& p : poly) { x0 = std::min(x0, p.x()); y0 = std::min(y0, p.y()); x1 = std::max(x1, p.x()); y1 = std::max(y1, p.y()); }
  r->i0 = std::max(0, static_cast<int>(std::floor(x0)));
  r->j0 = std::max(0, static_cast<int>(std::floor(y0)));
  r->i1 = std::min(nx - 1, static_cast<int>(std::floor(x1)));
  r->j1 = std::min(ny - 1, static_cast<int>(std::floor(y1)));
  if (r->empty()) return false;
  r->bits.assign(static_cast<size_t>(r->i1 - r->i0 + 1) * (r->j1 - r->j0 + 1), 0);
  std::vector<double> xs;
  const size_t n = poly.size();
  for (int j = r->j0; j <= r->j1; ++j) {
    ScanlineCrossings(poly, j + 0.5, &xs);
    for (size_t q = 0; q + 1 < xs.size(); q += 2) {
      const int ia = std::max(r->i0, static_cast<int>(std::ceil(xs[q] - 0.5)));
      const int ib = std::min(r->i1, static_cast<int>(std::floor(xs[q + 1] - 0.5)));
      for (int i = ia; i <= ib; ++i) r->at(i, j) = 1;
    }
  }
  // Edges, nudged a hair into the polygon so an edge lying exactly on a cell
  // boundary marks only the cell on the polygon's side (touching is not overlapping).
  double area2 = 0.0;
  for (size_t a = 0; a < n; ++a) area2 += poly[a].x() * poly[(a + 1) % n].y() - poly[(a + 1) % n].x() * poly[a].y();
  const double side = area2 >= 0 ? 1.0 : -1.0;
  for (size_t a = 0; a < n; ++a) {
    const Vec2& p = poly[a];
    const Vec2& q = poly[(a + 1) % n];
    const Vec2 d = q - p;
    const double len = d.norm();
    if (len <= 0) continue;
    const Vec2 inward = Vec2(-d.y(), d.x()) * (side * 1e-6 / len);
    MarkSegment(p + inward, q + inward, r);
  }
  return true;
}

struct GridWriter {
  const OccGridSpec& spec;
  std::vector<uint8_t>* labels;
  std::vector<uint8_t>* ranks;
  void Apply(const CellRaster& r, int k, Occ3dClass cls) {
    const uint8_t rank = static_cast<uint8_t>(Occ3dVoxelRank(cls));
    for (int j = r.j0; j <= r.j1; ++j) {
      const uint8_t* row = &r.bits[static_cast<size_t>(j - r.j0) * (r.i1 - r.i0 + 1)];
      for (int i = r.i0; i <= r.i1; ++i) {
        if (!row[i - r.i0]) continue;
        const size_t idx = spec.Index(i, j, k);
        if ((*ranks)[idx] < rank) {
          (*ranks)[idx] = rank;
          (*labels)[idx] = static_cast<uint8_t>(cls);
        }
      }
    }
  }
};

void VoxelisePart(const Part& part_S, Occ3dClass cls, const Pose2& X_ES, GridWriter* w) {
  const OccGridSpec& g = w->spec;
  const double vs = g.voxel_size_m;
  if (part_S.bottom.size() < 3 || part_S.top.size() != part_S.bottom.size()) return;
  // Layers the part overlaps (ground: the layer its surface lies in).
  int k_lo, k_hi;
  double z0 = part_S.z0, z1 = part_S.z1;
  if (IsGroundClass(cls)) z0 = z1;
  if (z1 <= z0) {
    k_lo = k_hi = static_cast<int>(std::floor((z1 - g.z_min_m) / vs));
  } else {
    k_lo = static_cast<int>(std::floor((z0 - g.z_min_m) / vs));
    k_hi = static_cast<int>(std::ceil((z1 - g.z_min_m) / vs)) - 1;
  }
  k_lo = std::max(k_lo, 0);
  k_hi = std::min(k_hi, g.nz - 1);
  if (k_lo > k_hi) return;
  auto to_grid = [&](const Vec2& p_S) {
    const Vec2 p_E = X_ES * p_S;
    return Vec2((p_E.x() - g.x_min_m) / vs, (p_E.y() - g.y_min_m) / vs);
  };
  std::vector<Vec2> bottom, top;
  bottom.reserve(part_S.bottom.size());
  for (const Vec2& p : part_S.bottom) bottom.push_back(to_grid(p));
  bool prism = true;
  for (size_t i = 0; i < part_S.top.size(); ++i) {
    if ((part_S.top[i] - part_S.bottom[i]).squaredNorm() > 1e-12) { prism = false; break; }
  }
  CellRaster r;
  if (prism || z1 <= z0) {
    if (!RasterisePolygon(bottom, g.nx, g.ny, &r)) return;
    for (int k = k_lo; k <= k_hi; ++k) w->Apply(r, k, cls);
    return;
  }
  for (const Vec2& p : part_S.top) top.push_back(to_grid(p));
  for (int k = k_lo; k <= k_hi; ++k) {
    const double za = std::max(z0, g.z_min_m + k * vs), zb = std::min(z1, g.z_min_m + (k + 1) * vs);
    const double ta = (za - z0) / (z1 - z0), tb = (zb - z0) / (z1 - z0);
    std::vector<Vec2> pts;
    for (size_t i = 0; i < bottom.size(); ++i) {
      pts.push_back(bottom[i] + (top[i] - bottom[i]) * ta);
      pts.push_back(bottom[i] + (top[i] - bottom[i]) * tb);
    }
    if (!RasterisePolygon(ConvexHull(pts), g.nx, g.ny, &r)) continue;
    w->Apply(r, k, cls);
  }
}

// Amanatides-Woo traversal from o (grid units, inside the grid) along d, on
// A thread's marks: per voxel the label in the low 7 bits and the mark in the
// top bit (one array, so a step touches one cache line and the whole grid,
// 730 kB, stays in a core's L2; label and mask apart did not), inside a
// one-voxel border whose cells stop every ray: kSky above the grid, kWall on
// the other five sides. Leaving the grid is stepping into the border, so the
// traversal needs no bounds checks (they were a fifth of its instructions).
constexpr uint8_t kMarkBit = 0x80;
constexpr uint8_t kWall = 0x7F;
constexpr uint8_t kSky = 0x7E;
struct MarkGrid {
  int nx = 0, ny = 0, nz = 0;
  long sx = 0, sy = 0;  // strides of the bordered array
  std::vector<uint8_t> cells;

  long Index(int i, int j, int k) const { return (i + 1) * sx + (j + 1) * sy + (k + 1); }
  // The grid's labels, unmarked, inside the border (written once per size).
  void Load(const OccupancyGrid& grid) {
    const OccGridSpec& g = grid.spec;
    if (g.nx != nx || g.ny != ny || g.nz != nz) {
      nx = g.nx, ny = g.ny, nz = g.nz;
      sy = nz + 2;
      sx = static_cast<long>(ny + 2) * sy;
      cells.assign(static_cast<size_t>(nx + 2) * sx, kWall);
      for (long c = nz + 1; c < static_cast<long>(cells.size()); c += sy) cells[c] = kSky;
    }
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        std::memcpy(&cells[Index(i, j, 0)], &grid.labels[g.Index(i, j, 0)], nz);
      }
    }
  }
  // ORs this grid's marks into `mask` (0/1 per voxel, the grid's layout).
  void OrMarksInto(std::vector<uint8_t>* mask) const {
    uint8_t* out = mask->data();
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        const uint8_t* in = &cells[Index(i, j, 0)];
        for (int k = 0; k < nz; ++k) out[k] |= in[k] >> 7;
        out += nz;
      }
    }
  }
};

// Amanatides and Woo's traversal: the voxels a ray from `o` along `d` (both
// in grid units) crosses, one face at a time.
struct Dda {
  int i, j, k;
  int si, sj, sk;
  double tx, ty, tz, tdx, tdy, tdz;

  Dda(const Vec3& o, const Vec3& d)
      : i(static_cast<int>(std::floor(o.x()))), j(static_cast<int>(std::floor(o.y()))), k(static_cast<int>(std::floor(o.z()))) {
    si = d.x() > 0 ? 1 : -1, sj = d.y() > 0 ? 1 : -1, sk = d.z() > 0 ? 1 : -1;
    const double inf = 1e300;
    tdx = d.x() != 0 ? std::abs(1.0 / d.x()) : inf, tdy = d.y() != 0 ? std::abs(1.0 / d.y()) : inf,
    tdz = d.z() != 0 ? std::abs(1.0 / d.z()) : inf;
    tx = d.x() != 0 ? (si > 0 ? (i + 1 - o.x()) : (o.x() - i)) * tdx : inf;
    ty = d.y() != 0 ? (sj > 0 ? (j + 1 - o.y()) : (o.y() - j)) * tdy : inf;
    tz = d.z() != 0 ? (sk > 0 ? (k + 1 - o.z()) : (o.z() - k)) * tdz : inf;
  }
  bool Inside(const OccGridSpec& g) const { return i >= 0 && j >= 0 && k >= 0 && i < g.nx && j < g.ny && k < g.nz; }
  /// Crosses into the next voxel; returns the axis crossed (0 x, 1 y, 2 z).
  int Step() {
    if (tx <= ty && tx <= tz) {
      i += si, tx += tdx;
      return 0;
    }
    if (ty <= tz) {
      j += sj, ty += tdy;
      return 1;
    }
    k += sk, tz += tdz;
    return 2;
  }
};

// A lidar beam: marks the voxels it traverses up to and including the first
// occupied one, or nothing when it leaves through the top unblocked (no echo).
void CastBeam(const MarkGrid& m, const Vec3& o, const Vec3& d, uint8_t* cells, std::vector<uint32_t>* scratch) {
  Dda r(o, d);
  if (r.i < 0 || r.j < 0 || r.k < 0 || r.i >= m.nx || r.j >= m.ny || r.k >= m.nz) return;
  const long stride[3] = {m.sx * r.si, m.sy * r.sj, r.sk};
  scratch->clear();
  long idx = m.Index(r.i, r.j, r.k);
  while (true) {
    const uint8_t label = cells[idx] & ~kMarkBit;
    if (label != kFreeLabel) {
      if (label == kSky) scratch->clear();  // into the sky: no echo
      else if (label != kWall) scratch->push_back(static_cast<uint32_t>(idx));
      break;  // blocked (the hit voxel is observed), or out of the grid
    }
    scratch->push_back(static_cast<uint32_t>(idx));
    idx += stride[r.Step()];
  }
  for (uint32_t v : *scratch) cells[v] |= kMarkBit;
}

Vec3 ToGrid(const OccGridSpec& g, const Vec3& p_E) {
  return Vec3((p_E.x() - g.x_min_m) / g.voxel_size_m, (p_E.y() - g.y_min_m) / g.voxel_size_m,
              (p_E.z() - g.z_min_m) / g.voxel_size_m);
}

// A ray job: a camera and a range of occupied voxels, or a range of lidar azimuths.
struct RayJob {
  bool lidar = false;
  int row0 = 0, row1 = 0;
};

// The camera rays' targets: occupied voxels on a solid's surface (flat indices).
struct Occupied {
  std::vector<uint32_t> index;
};

// True when all six face neighbours of (i, j, k) are inside the grid and
// occupied: a ray to its centre enters it through one of them, so it is
// blocked at the solid's surface before reaching it.
bool Buried(const OccupancyGrid& grid, int i, int j, int k) {
  const OccGridSpec& g = grid.spec;
  if (i == 0 || j == 0 || k == 0 || i + 1 == g.nx || j + 1 == g.ny || k + 1 == g.nz) return false;
  const uint8_t* c = &grid.labels[g.Index(i, j, k)];
  const long sx = static_cast<long>(g.ny) * g.nz, sy = g.nz;
  return c[-sx] != kFreeLabel && c[sx] != kFreeLabel && c[-sy] != kFreeLabel && c[sy] != kFreeLabel &&
         c[-1] != kFreeLabel && c[1] != kFreeLabel;
}

// Into `o`, reusing its capacity (the scratch's: no reallocation per call).
void ListSurfaceVoxels(const OccupancyGrid& grid, Occupied* out) {
  Occupied& o = *out;
  o.index.clear();
  const OccGridSpec& g = grid.spec;
  const uint8_t* labels = grid.labels.data();
  size_t idx = 0;
  for (int i = 0; i < g.nx; ++i) {
    for (int j = 0; j < g.ny; ++j) {
      for (int k = 0; k < g.nz; ++k, ++idx) {
        if (labels[idx] != kFreeLabel && !Buried(grid, i, j, k)) o.index.push_back(static_cast<uint32_t>(idx));
      }
    }
  }
}


// The camera rays' paths. A camera's centre is fixed in the ego-centred grid,
// so the voxels a ray from it to a voxel's centre traverses depend on that
// voxel alone: each path is traced once, the first time its voxel is a target
// (after a few decisions, rarely: the ground and the buildings stay), and kept
// as 2-bit axis steps. A mask walks the stored steps: no arithmetic and no
// branch on the axis, the traversal's unpredictable part (a third less time
// than tracing every ray anew). The walk visits exactly the voxels the
// traversal would: the path runs to the target voxel (or out of the grid, if
// round-off ever made the traversal miss it) and the walk stops at the first
// occupied voxel on it.
class CameraRayPaths {
 public:
  struct Ray {
    uint32_t byte = 0;    // first byte of its steps in `steps_`, four per byte
    uint16_t steps = 0;   // voxels after the camera's
    uint8_t camera = 0;
    uint8_t signs = 0;    // bit a set: negative direction along axis a
  };

  CameraRayPaths(const OccGridSpec& g, const CameraRig& rig) : spec_(g), cameras_(rig.cameras) {
    if (rig.cameras.size() > 255) throw std::invalid_argument("Voxeliser: at most 255 cameras");
    MarkGrid layout;
    layout.nx = g.nx, layout.ny = g.ny, layout.nz = g.nz, layout.sy = g.nz + 2;
    layout.sx = static_cast<long>(g.ny + 2) * (g.nz + 2);
    for (const CameraSpec& c : rig.cameras) {
      const Vec3 o = ToGrid(g, c.X_EC.translation());
      const Dda r(o, Vec3::Zero());
      origin_.push_back(o);
      origin_index_.push_back(r.Inside(g) ? layout.Index(r.i, r.j, r.k) : -1);
      R_CE_.push_back(c.X_EC.linear().transpose());
    }
    begin_.assign(g.num_voxels(), 0);
    count_.assign(g.num_voxels(), 0);
    traced_.assign(g.num_voxels(), 0);
  }

  bool Matches(const OccGridSpec& g, const CameraRig& rig) const {
    const OccGridSpec& a = spec_;
    if (!(a.x_min_m == g.x_min_m && a.y_min_m == g.y_min_m && a.z_min_m == g.z_min_m && a.x_max_m == g.x_max_m &&
          a.y_max_m == g.y_max_m && a.z_max_m == g.z_max_m && a.voxel_size_m == g.voxel_size_m &&
          a.voxel_height_m == g.voxel_height_m && a.nx == g.nx && a.ny == g.ny && a.nz == g.nz) ||
        cameras_.size() != rig.cameras.size()) {
      return false;
    }
    for (size_t c = 0; c < cameras_.size(); ++c) {
      const PinholeIntrinsics &x = cameras_[c].intrinsics, &y = rig.cameras[c].intrinsics;
      if (x.fx != y.fx || x.fy != y.fy || x.cx != y.cx || x.cy != y.cy || x.width != y.width || x.height != y.height ||
          !(cameras_[c].X_EC.matrix().array() == rig.cameras[c].X_EC.matrix().array()).all()) {
        return false;
      }
    }
    return true;
  }

  /// Traces the rays to every listed voxel not traced yet.
  void TraceMissing(const std::vector<uint32_t>& voxels) {
    for (uint32_t v : voxels) {
      if (!traced_[v]) Trace(v);
    }
  }

  /// Marks what the rays from every camera that sees voxel v (traced) to its
  /// centre traverse, up to and including the first occupied voxel.
  void Walk(const MarkGrid& m, uint32_t v, uint8_t* cells) const {
    for (uint32_t n = begin_[v], end = begin_[v] + count_[v]; n < end; ++n) {
      const Ray& ray = rays_[n];
      const long stride[3] = {ray.signs & 1 ? -m.sx : m.sx, ray.signs & 2 ? -m.sy : m.sy, ray.signs & 4 ? -1L : 1L};
      const uint8_t* steps = &steps_[ray.byte];
      long idx = origin_index_[ray.camera];
      uint64_t bits = 0;  // the next steps, two bits each, reloaded every 32
      for (uint32_t s = 0;; ++s) {
        const uint8_t c = cells[idx];
        cells[idx] = c | kMarkBit;
        if ((c & ~kMarkBit) != kFreeLabel || s == ray.steps) break;
        if ((s & 31) == 0) std::memcpy(&bits, steps + s / 4, sizeof bits);  // steps_ ends in kPad bytes
        idx += stride[bits & 3];
        bits >>= 2;
      }
    }
  }

 private:
  // Zero bytes after the last ray's steps: Walk reads eight at a time.
  static constexpr size_t kPad = 8;

  void Trace(uint32_t v) {
    const OccGridSpec& g = spec_;
    steps_.resize(steps_.size() - std::min(steps_.size(), kPad));
    const int k = static_cast<int>(v % g.nz), j = static_cast<int>(v / g.nz % g.ny), i = static_cast<int>(v / g.nz / g.ny);
    double x, y, z;
    g.VoxelCenter(i, j, k, &x, &y, &z);
    begin_[v] = static_cast<uint32_t>(rays_.size());
    for (size_t c = 0; c < cameras_.size(); ++c) {
      if (origin_index_[c] < 0) continue;  // a camera outside the grid marks nothing
      const Vec3 d_E = Vec3(x, y, z) - cameras_[c].X_EC.translation();
      if (!InImage(c, d_E)) continue;
      Dda r(origin_[c], d_E / g.voxel_size_m);
      Ray ray;
      ray.byte = static_cast<uint32_t>(steps_.size());
      ray.camera = static_cast<uint8_t>(c);
      ray.signs = (r.si < 0 ? 1 : 0) | (r.sj < 0 ? 2 : 0) | (r.sk < 0 ? 4 : 0);
      uint32_t n = 0;
      uint8_t byte = 0;
      while (!(r.i == i && r.j == j && r.k == k)) {
        const int a = r.Step();
        if (!r.Inside(g)) break;
        byte |= static_cast<uint8_t>(a << (2 * (n & 3)));
        if ((++n & 3) == 0) steps_.push_back(byte), byte = 0;
      }
      if ((n & 3) != 0) steps_.push_back(byte);
      ray.steps = static_cast<uint16_t>(n);
      rays_.push_back(ray);
    }
    steps_.resize(steps_.size() + kPad, 0);
    count_[v] = static_cast<uint8_t>(rays_.size() - begin_[v]);
    traced_[v] = 1;
  }

  // Whether the point at `d_E` from camera c's centre projects into its image.
  bool InImage(size_t c, const Vec3& d_E) const {
    const PinholeIntrinsics& k = cameras_[c].intrinsics;
    const Eigen::Matrix3d& R_CE = R_CE_[c];
    const double z_C = R_CE.row(2).dot(d_E);
    if (z_C <= 1e-6) return false;
    const double u = k.fx * R_CE.row(0).dot(d_E) / z_C + k.cx, v = k.fy * R_CE.row(1).dot(d_E) / z_C + k.cy;
    return !(u < -0.5 || v < -0.5 || u >= k.width - 0.5 || v >= k.height - 0.5);
  }

  OccGridSpec spec_;
  std::vector<CameraSpec> cameras_;
  std::vector<Vec3> origin_;            // per camera, grid units
  std::vector<long> origin_index_;      // per camera, MarkGrid index; -1 outside the grid
  std::vector<Eigen::Matrix3d> R_CE_;   // per camera
  std::vector<uint32_t> begin_;         // per voxel: its rays are [begin_, begin_ + count_)
  std::vector<uint8_t> count_, traced_;
  std::vector<Ray> rays_;
  std::vector<uint8_t> steps_;
};

}  // namespace

struct Voxeliser::Scratch {
  std::mutex mutex;
  std::vector<uint8_t> ranks;
  std::vector<MarkGrid> cam, lid;
  Occupied occ;
};

Vec3 LidarBeamDirection(const VoxeliserConfig& cfg, int azimuth_step, int beam) {
  const double az = 2.0 * kPi * azimuth_step / cfg.lidar_azimuth_steps;
  const double el_deg = cfg.lidar_elevation_min_deg + (cfg.lidar_elevation_max_deg - cfg.lidar_elevation_min_deg) * beam /
                                                          std::max(1, cfg.lidar_beams - 1);
  const double el = el_deg * kPi / 180.0;
  return Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

int Occ3dVoxelRank(Occ3dClass c) {
  switch (c) {
    case Occ3dClass::kFree: return 0;
    case Occ3dClass::kTerrain: return 1;
    case Occ3dClass::kOtherFlat: return 2;
    case Occ3dClass::kDriveableSurface: return 3;
    case Occ3dClass::kSidewalk: return 4;  // the kerb face stands on the sidewalk's edge
    case Occ3dClass::kVegetation: return 5;
    case Occ3dClass::kManmade: return 6;
    case Occ3dClass::kBarrier: case Occ3dClass::kTrafficCone: case Occ3dClass::kOthers: return 7;
    default: return 8;  // agents
  }
}

Voxeliser::Voxeliser(const VoxeliserConfig& config) : config_(config), scratch_(std::make_shared<Scratch>()) {
  if (config.lidar_beams <= 0 || config.lidar_azimuth_steps <= 0 || config.threads <= 0) {
    throw std::invalid_argument("VoxeliserConfig: ray counts and threads must be > 0, got lidar " +
                                std::to_string(config.lidar_beams) + "x" +
                                std::to_string(config.lidar_azimuth_steps) + ", threads " + std::to_string(config.threads));
  }
}

OccupancyGrid Voxeliser::Voxelise(const RenderScene& scene) const {
  OccupancyGrid grid;
  std::lock_guard<std::mutex> lock(scratch_->mutex);
  VoxeliseInto(scene, &grid);
  return grid;
}

void Voxeliser::VoxeliseInto(const RenderScene& scene, OccupancyGrid* grid_ptr) const {
  OccupancyGrid& grid = *grid_ptr;
  const Pose2& X_SE = scene.X_SE();
  grid.spec = Occ3dGrid();
  grid.X_WE = Pose2(X_SE.x + scene.origin_W().x(), X_SE.y + scene.origin_W().y(), X_SE.yaw);
  grid.t_s = 0.0;
  grid.labels.resize(grid.spec.num_voxels());
  std::fill(grid.labels.begin(), grid.labels.end(), kFreeLabel);
  std::vector<uint8_t>& ranks = scratch_->ranks;
  ranks.resize(grid.labels.size());
  std::fill(ranks.begin(), ranks.end(), 0);
  GridWriter w{grid.spec, &grid.labels, &ranks};
  const Pose2 X_ES = X_SE.Inverse();
  const double reach = 0.5 * std::hypot(grid.spec.x_max_m - grid.spec.x_min_m, grid.spec.y_max_m - grid.spec.y_min_m);
  for (const ClassLayer& layer : scene.static_layers()) {
    for (const Part& p : layer.parts) VoxelisePart(p, layer.cls, X_ES, &w);
  }
  for (const Instance& inst : scene.instances()) {
    const Box& b = inst.box_S;
    const double r = 0.5 * std::hypot(b.length, b.width);
    if (std::hypot(b.center.x() - X_SE.x, b.center.y() - X_SE.y) > reach + r) continue;
    for (const Part& p : inst.PartsInScene()) VoxelisePart(p, inst.cls, X_ES, &w);
  }
}

namespace {
// The camera paths of this process, for the last rig and grid asked for (one
// of each in practice): kept across Voxelisers, so the runs a worker process
// serves trace each path once. Mask computations take turns on it.
struct ProcessPaths {
  std::mutex mutex;
  std::unique_ptr<CameraRayPaths> paths;

  static ProcessPaths& Get() {
    static ProcessPaths p;
    return p;
  }
  // The paths for (g, rig) with every voxel of `occ` traced; hold `mutex`.
  const CameraRayPaths* For(const OccGridSpec& g, const CameraRig& rig, const Occupied& occ) {
    if (!paths || !paths->Matches(g, rig)) {
      paths.reset();
      paths = std::make_unique<CameraRayPaths>(g, rig);
    }
    paths->TraceMissing(occ.index);
    return paths.get();
  }
};

void RunJobs(const VoxeliserConfig& cfg, const OccupancyGrid& grid, const CameraRayPaths* paths, const Occupied* occ,
             const std::vector<RayJob>& jobs, std::vector<uint8_t>* cam_mask, std::vector<uint8_t>* lidar_mask,
             std::vector<MarkGrid>* cam_scratch, std::vector<MarkGrid>* lid_scratch) {
  const OccGridSpec& g = grid.spec;
  const int nthreads = std::max(1, std::min<int>(cfg.threads, static_cast<int>(jobs.size())));
  if (static_cast<int>(cam_scratch->size()) < nthreads) cam_scratch->resize(nthreads);
  if (static_cast<int>(lid_scratch->size()) < nthreads) lid_scratch->resize(nthreads);
  std::vector<MarkGrid>& cam = *cam_scratch;
  std::vector<MarkGrid>& lid = *lid_scratch;
  auto worker = [&](int t) {
    std::vector<uint32_t> scratch;
    // Each thread marks its own copy of the labels.
    if (cam_mask) cam[t].Load(grid);
    if (lidar_mask) lid[t].Load(grid);
    for (size_t n = t; n < jobs.size(); n += nthreads) {
      const RayJob& job = jobs[n];
      if (!job.lidar) {
        for (int n = job.row0; n < job.row1; ++n) paths->Walk(cam[t], occ->index[n], cam[t].cells.data());
      } else {
        const Vec3 o = ToGrid(g, LidarTopInEgo().translation());
        const Eigen::Matrix3d R = LidarTopInEgo().linear();
        for (int a = job.row0; a < job.row1; ++a) {
          for (int b = 0; b < cfg.lidar_beams; ++b) {
            CastBeam(lid[t], o, R * LidarBeamDirection(cfg, a, b), lid[t].cells.data(), &scratch);
          }
        }
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < nthreads; ++t) threads.emplace_back(worker, t);
  worker(0);
  for (auto& th : threads) th.join();
  // The mask: a voxel is observed when any thread marked it.
  auto merge = [&](std::vector<uint8_t>* out, const std::vector<MarkGrid>& parts) {
    out->assign(g.num_voxels(), 0);
    for (int t = 0; t < nthreads; ++t) parts[t].OrMarksInto(out);
  };
  if (cam_mask) merge(cam_mask, cam);
  if (lidar_mask) merge(lidar_mask, lid);
}

std::vector<RayJob> CameraJobs(const Occupied& occ) {
  std::vector<RayJob> jobs;
  const int n = static_cast<int>(occ.index.size());
  const int block = std::max(1, n / 16);
  for (int r = 0; r < n; r += block) jobs.push_back({false, r, std::min(n, r + block)});
  return jobs;
}

std::vector<RayJob> LidarJobs(const VoxeliserConfig& cfg) {
  std::vector<RayJob> jobs;
  const int block = std::max(1, cfg.lidar_azimuth_steps / 8);
  for (int a = 0; a < cfg.lidar_azimuth_steps; a += block) jobs.push_back({true, a, std::min(cfg.lidar_azimuth_steps, a + block)});
  return jobs;
}
}  // namespace

std::vector<uint8_t> Voxeliser::CameraMask(const OccupancyGrid& grid, const CameraRig& rig) const {
  std::vector<uint8_t> mask;
  std::lock_guard<std::mutex> lock(scratch_->mutex);
  Occupied& occ = scratch_->occ;
  ListSurfaceVoxels(grid, &occ);
  ProcessPaths& shared = ProcessPaths::Get();
  std::lock_guard<std::mutex> paths_lock(shared.mutex);
  RunJobs(config_, grid, shared.For(grid.spec, rig, occ), &occ, CameraJobs(occ), &mask, nullptr, &scratch_->cam, &scratch_->lid);
  return mask;
}

std::vector<uint8_t> Voxeliser::LidarMask(const OccupancyGrid& grid) const {
  std::vector<uint8_t> mask;
  std::lock_guard<std::mutex> lock(scratch_->mutex);
  RunJobs(config_, grid, nullptr, nullptr, LidarJobs(config_), nullptr, &mask, &scratch_->cam, &scratch_->lid);
  return mask;
}

Occ3dLabels Voxeliser::Compute(const RenderScene& scene, const CameraRig& rig) const {
  Occ3dLabels out;
  Compute(scene, rig, &out);
  return out;
}

void Voxeliser::Compute(const RenderScene& scene, const CameraRig& rig, Occ3dLabels* out) const {
  std::lock_guard<std::mutex> lock(scratch_->mutex);
  VoxeliseInto(scene, &out->semantics);
  Occupied& occ = scratch_->occ;
  ListSurfaceVoxels(out->semantics, &occ);
  std::vector<RayJob> jobs = CameraJobs(occ);
  const std::vector<RayJob> lidar = LidarJobs(config_);
  jobs.insert(jobs.end(), lidar.begin(), lidar.end());
  ProcessPaths& shared = ProcessPaths::Get();
  std::lock_guard<std::mutex> paths_lock(shared.mutex);
  RunJobs(config_, out->semantics, shared.For(out->semantics.spec, rig, occ), &occ, jobs, &out->mask_camera, &out->mask_lidar, &scratch_->cam, &scratch_->lid);
}

void Voxeliser::ComputeWithCameraMask(const RenderScene& scene, const CameraRig& rig, Occ3dLabels* out) const {
  std::lock_guard<std::mutex> lock(scratch_->mutex);
  VoxeliseInto(scene, &out->semantics);
  Occupied& occ = scratch_->occ;
  ListSurfaceVoxels(out->semantics, &occ);
  ProcessPaths& shared = ProcessPaths::Get();
  std::lock_guard<std::mutex> paths_lock(shared.mutex);
  RunJobs(config_, out->semantics, shared.For(out->semantics.spec, rig, occ), &occ, CameraJobs(occ), &out->mask_camera, nullptr, &scratch_->cam,
          &scratch_->lid);
  out->mask_lidar.clear();
}

}  // namespace occloop
