#include "tests/model/synthetic_scene.h"

#include <cmath>
#include <limits>

#include "core/occ3d.h"
#include "core/time_base.h"

namespace occloop::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Nearest hit along p + t d (t > 0); returns t and the class.
double CastRay(const SyntheticScene& s, const Vec3& p, const Vec3& d, uint8_t* cls) {
  double best = kInf;
  if (d.z() < 0) {
    const double t = (s.ground_top_m - p.z()) / d.z();
    if (t > 0) {
      best = t;
      *cls = s.ground_class;
    }
  }
  for (const auto& b : s.boxes) {
    double t0 = 0, t1 = kInf;
    const double lo[3] = {b.x0, b.y0, b.z0}, hi[3] = {b.x1, b.y1, b.z1};
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        if (p[a] < lo[a] || p[a] > hi[a]) miss = true;
        continue;
      }
      double ta = (lo[a] - p[a]) / d[a], tb = (hi[a] - p[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) miss = true;
    }
    if (!miss && t0 > 0 && t0 < best) {
      best = t0;
      *cls = b.cls;
    }
  }
  return best;
}

uint8_t ClassAt(const SyntheticScene& s, const Vec3& p) {
  for (const auto& b : s.boxes)
    if (p.x() >= b.x0 && p.x() < b.x1 && p.y() >= b.y0 && p.y() < b.y1 && p.z() >= b.z0 && p.z() < b.z1) return b.cls;
  if (p.z() < s.ground_top_m) return s.ground_class;
  return kFreeLabel;
}

model::TrainingFrame MakeFrame(const SyntheticScene& s, const CameraRig& rig, int k, bool with_mask) {
  model::TrainingFrame f;
  f.X_WE = Isometry3::Identity();
  f.X_WE.translation() = Vec3(s.speed_mps * kKeyframeDt_s * k, 0, 0);
  const OccGridSpec& g = Occ3dGrid();
  f.has_occupancy = true;
  f.occupancy.spec = g;
  f.occupancy.labels.assign(g.num_voxels(), kFreeLabel);
  f.occupancy.X_WE = Pose2::FromIsometry3(f.X_WE);
  f.occupancy.t_s = kKeyframeDt_s * k;
  for (int i = 0; i < g.nx; ++i)
    for (int j = 0; j < g.ny; ++j)
      for (int kk = 0; kk < g.nz; ++kk) {
        double x, y, z;
        g.VoxelCenter(i, j, kk, &x, &y, &z);
        f.occupancy.labels[g.Index(i, j, kk)] = ClassAt(s, f.X_WE * Vec3(x, y, z));
      }
  if (with_mask) f.camera_mask.assign(g.num_voxels(), 0);
  for (const auto& cam : rig.cameras) {
    const auto& K = cam.intrinsics;
    model::LabeledView v;
    v.image.width = K.width;
    v.image.height = K.height;
    v.image.data.assign(static_cast<size_t>(K.width) * K.height * 3, 0);
    v.depth_m.assign(static_cast<size_t>(K.width) * K.height, 0.0f);
    v.semantic.assign(static_cast<size_t>(K.width) * K.height, 255);
    const Isometry3 X_WC = f.X_WE * cam.X_EC;
    for (int y = 0; y < K.height; ++y)
      for (int x = 0; x < K.width; ++x) {
        const Vec3 d_C((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
        const Vec3 d_W = X_WC.linear() * d_C;
        const Vec3 o_W = X_WC.translation();
        uint8_t cls = kFreeLabel;
        const double t = CastRay(s, o_W, d_W, &cls);
        const size_t p = static_cast<size_t>(y) * K.width + x;
        // Sky: a light blue, no labels.
        std::array<uint8_t, 3> rgb = {150, 190, 235};
        if (std::isfinite(t)) {
          const Vec3 hit_E = f.X_WE.inverse() * (o_W + t * d_W);
          int i, j, kk;
          if (g.VoxelOf(hit_E.x(), hit_E.y(), hit_E.z() - 1e-6, &i, &j, &kk)) {
            v.depth_m[p] = static_cast<float>(t);  // z-depth: d_C has z = 1
            v.semantic[p] = cls;
            rgb = Occ3dColor(static_cast<Occ3dClass>(cls));
          }
          if (with_mask) {
            const Vec3 o_E = cam.X_EC.translation();
            const Vec3 d_E = cam.X_EC.linear() * d_C;
            const double len = d_E.norm();
            for (double r = 0.0; r <= t * len + 0.2; r += 0.2) {
              const Vec3 q = o_E + d_E * (r / len);
              if (g.VoxelOf(q.x(), q.y(), q.z(), &i, &j, &kk)) f.camera_mask[g.Index(i, j, kk)] = 1;
            }
          }
        }
        for (int c = 0; c < 3; ++c) v.image.data[3 * p + c] = rgb[c];
      }
    f.views.push_back(std::move(v));
  }
  return f;
}

}  // namespace

model::TrainingSample MakeSyntheticSample(const SyntheticScene& scene, const CameraRig& rig, int current, int history,
                                          int future, const std::string& token, bool with_masks) {
  model::TrainingSample s;
  s.token = token;
  s.rig = rig;
  s.current = MakeFrame(scene, rig, current, with_masks);
  for (int h = 1; h <= history; ++h) s.history.push_back(MakeFrame(scene, rig, current - h, false));
  for (int k = 1; k <= future; ++k) s.future.push_back(MakeFrame(scene, rig, current + k, with_masks));
  std::vector<model::EgoMotionSample> motion(5, {scene.speed_mps, 0.0, 0.0});
  s.ego_state = model::MakeEgoState(motion, model::RouteCommand::kStraight);
  s.command = model::RouteCommand::kStraight;
  for (int k = 0; k < kHorizonWaypoints; ++k) s.future_trajectory.p_E[k] = Vec2(scene.speed_mps * kKeyframeDt_s * (k + 1), 0);
  s.num_future_waypoints = kHorizonWaypoints;
  return s;
}

std::vector<SyntheticScene> TwoTestScenes() {
  SyntheticScene a;
  a.boxes = {{8.0, 12.8, -1.6, 1.6, 0.6, 2.2, 4},      // car ahead
             {-9.6, -4.8, 6.4, 11.2, 0.6, 3.8, 15},    // building left behind
             {16.0, 19.2, -12.8, -8.0, 0.6, 2.2, 16}};  // vegetation right ahead
  SyntheticScene b;
  b.boxes = {{-12.8, -8.0, -3.2, 0.0, 0.6, 2.2, 4},     // car behind
             {4.8, 9.6, -11.2, -6.4, 0.6, 3.8, 15},     // building right
             {12.8, 16.0, 8.0, 12.8, 0.6, 2.2, 16}};    // vegetation left ahead
  return {a, b};
}

}  // namespace occloop::testing
