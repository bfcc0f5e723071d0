#include "render/voxeliser.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "render/rasteriser.h"
#include "fixtures/street_scene.h"
#include "tests/render/street_render_scene.h"

namespace occloop {
namespace {

uint8_t LabelAt(const OccupancyGrid& g, double x, double y, double z) {
  int i, j, k;
  if (!g.spec.VoxelOf(x, y, z, &i, &j, &k)) return 255;
  return g.at(i, j, k);
}

// The textbook Amanatides-Woo traversal (one branch per step, ties to x then
// y), written independently of render/voxeliser.cc's loop on the marked
// copy of the labels: the masks of the two must be equal voxel for voxel.
void ReferenceRay(const OccupancyGrid& grid, const Vec3& o, const Vec3& d, bool need_return, std::vector<uint8_t>* mask) {
  const OccGridSpec& g = grid.spec;
  int i = static_cast<int>(std::floor(o.x())), j = static_cast<int>(std::floor(o.y())), k = static_cast<int>(std::floor(o.z()));
  if (i < 0 || j < 0 || k < 0 || i >= g.nx || j >= g.ny || k >= g.nz) return;
  const int si = d.x() > 0 ? 1 : -1, sj = d.y() > 0 ? 1 : -1, sk = d.z() > 0 ? 1 : -1;
  const double inf = 1e300;
  const double tdx = d.x() != 0 ? std::abs(1.0 / d.x()) : inf, tdy = d.y() != 0 ? std::abs(1.0 / d.y()) : inf,
               tdz = d.z() != 0 ? std::abs(1.0 / d.z()) : inf;
  double tx = d.x() != 0 ? (si > 0 ? (i + 1 - o.x()) : (o.x() - i)) * tdx : inf;
  double ty = d.y() != 0 ? (sj > 0 ? (j + 1 - o.y()) : (o.y() - j)) * tdy : inf;
  double tz = d.z() != 0 ? (sk > 0 ? (k + 1 - o.z()) : (o.z() - k)) * tdz : inf;
  std::vector<size_t> path;
  while (true) {
    path.push_back(g.Index(i, j, k));
    if (grid.at(i, j, k) != kFreeLabel) break;
    if (tx <= ty && tx <= tz) {
      i += si;
      tx += tdx;
      if (i < 0 || i >= g.nx) break;
    } else if (ty <= tz) {
      j += sj;
      ty += tdy;
      if (j < 0 || j >= g.ny) break;
    } else {
      k += sk;
      tz += tdz;
      if (k >= g.nz && need_return) return;  // into the sky: no echo
      if (k < 0 || k >= g.nz) break;
    }
  }
  for (size_t v : path) (*mask)[v] = 1;
}

std::vector<uint8_t> ReferenceCameraMask(const OccupancyGrid& grid, const CameraRig& rig) {
  const OccGridSpec& g = grid.spec;
  std::vector<uint8_t> mask(g.num_voxels(), 0);
  const double vs = g.voxel_size_m;
  for (const CameraSpec& c : rig.cameras) {
    const PinholeIntrinsics& K = c.intrinsics;
    const Vec3 p_EC = c.X_EC.translation();
    const Vec3 o((p_EC.x() - g.x_min_m) / vs, (p_EC.y() - g.y_min_m) / vs, (p_EC.z() - g.z_min_m) / vs);
    for (int i = 0; i < g.nx; ++i) {
      for (int j = 0; j < g.ny; ++j) {
        for (int k = 0; k < g.nz; ++k) {
          if (grid.at(i, j, k) == kFreeLabel) continue;
          // Buried voxels (six occupied face neighbours in the grid) are no targets.
          const bool inside = i > 0 && j > 0 && k > 0 && i + 1 < g.nx && j + 1 < g.ny && k + 1 < g.nz;
          if (inside && grid.at(i - 1, j, k) != kFreeLabel && grid.at(i + 1, j, k) != kFreeLabel &&
              grid.at(i, j - 1, k) != kFreeLabel && grid.at(i, j + 1, k) != kFreeLabel &&
              grid.at(i, j, k - 1) != kFreeLabel && grid.at(i, j, k + 1) != kFreeLabel) {
            continue;
          }
          double x, y, z;
          g.VoxelCenter(i, j, k, &x, &y, &z);
          const Vec3 d_E = Vec3(x, y, z) - p_EC;
          const Vec3 d_C = c.X_EC.linear().transpose() * d_E;
          if (d_C.z() <= 1e-6) continue;
          const double u = K.fx * d_C.x() / d_C.z() + K.cx, v = K.fy * d_C.y() / d_C.z() + K.cy;
          if (u < -0.5 || v < -0.5 || u >= K.width - 0.5 || v >= K.height - 0.5) continue;
          ReferenceRay(grid, o, d_E / vs, false, &mask);
        }
      }
    }
  }
  return mask;
}

std::vector<uint8_t> ReferenceLidarMask(const OccupancyGrid& grid, const VoxeliserConfig& cfg) {
  const OccGridSpec& g = grid.spec;
  std::vector<uint8_t> mask(g.num_voxels(), 0);
  const Vec3 p = LidarTopInEgo().translation();
  const Vec3 o((p.x() - g.x_min_m) / g.voxel_size_m, (p.y() - g.y_min_m) / g.voxel_size_m, (p.z() - g.z_min_m) / g.voxel_size_m);
  for (int a = 0; a < cfg.lidar_azimuth_steps; ++a) {
    for (int b = 0; b < cfg.lidar_beams; ++b) {
      ReferenceRay(grid, o, LidarTopInEgo().linear() * LidarBeamDirection(cfg, a, b), true, &mask);
    }
  }
  return mask;
}

// Two poses (one on voxel boundaries, one turned and off-grid), one and two
// threads: the masks equal the textbook traversal's exactly.
TEST(Voxeliser, MasksEqualTheTextbookTraversal) {
  const StaticMap map = testing::TestStreet(/*wall_x=*/20.2);
  RenderScene scene(map, SceneConfig{});
  for (const Pose2& X_WE : {Pose2(testing::kEgoX, testing::kEgoY, 0.0), Pose2(testing::kEgoX + 0.137, testing::kEgoY - 0.291, 0.61)}) {
    WorldState s = testing::TestState();
    s.ego.X_WE = X_WE;
    scene.Update(s);
    for (int threads : {1, 2}) {
      VoxeliserConfig cfg;
      cfg.threads = threads;
      const Occ3dLabels labels = Voxeliser(cfg).Compute(scene, NuScenesRig());
      const std::vector<uint8_t> cam = ReferenceCameraMask(labels.semantics, NuScenesRig());
      const std::vector<uint8_t> lid = ReferenceLidarMask(labels.semantics, cfg);
      EXPECT_GT(std::count(cam.begin(), cam.end(), 1), 10000);
      EXPECT_GT(std::count(lid.begin(), lid.end(), 1), 10000);
      EXPECT_TRUE(labels.mask_camera == cam) << "yaw " << X_WE.yaw << ", " << threads << " threads";
      EXPECT_TRUE(labels.mask_lidar == lid) << "yaw " << X_WE.yaw << ", " << threads << " threads";
    }
  }
}

TEST(Voxeliser, LidarBeamsSpanTheHdl32Fan) {
  const VoxeliserConfig cfg;  // 32 beams from -30.67 to +10.67 degrees, 1080 azimuth steps
  const Vec3 lowest_ahead = LidarBeamDirection(cfg, 0, 0);
  EXPECT_NEAR(lowest_ahead.x(), 0.860119, 1e-6);  // cos(-30.67 deg)
  EXPECT_NEAR(lowest_ahead.y(), 0.0, 1e-12);
  EXPECT_NEAR(lowest_ahead.z(), -0.510093, 1e-6);  // sin(-30.67 deg)
  const Vec3 highest_left = LidarBeamDirection(cfg, 270, 31);  // a quarter turn counter-clockwise
  EXPECT_NEAR(highest_left.x(), 0.0, 1e-12);
  EXPECT_NEAR(highest_left.y(), 0.982710, 1e-6);  // cos(10.67 deg)
  EXPECT_NEAR(highest_left.z(), 0.185152, 1e-6);  // sin(10.67 deg)
}

TEST(Voxeliser, GroundLayerAndSolids) {
  testing::StreetRenderScene street;
  const OccupancyGrid g = Voxeliser().Voxelise(street.scene);
  ASSERT_EQ(g.labels.size(), 200u * 200u * 16u);
  // Ground surface z = 0 lies in layer k = 2 ([-0.2, 0.2] m).
  EXPECT_EQ(LabelAt(g, 30.1, -1.0, 0.0), static_cast<uint8_t>(Occ3dClass::kDriveableSurface));
  EXPECT_EQ(LabelAt(g, 30.1, -1.0, -0.5), kFreeLabel);
  EXPECT_EQ(LabelAt(g, 30.1, -1.0, 0.5), kFreeLabel);
  EXPECT_EQ(LabelAt(g, 30.1, 5.0, 0.0), static_cast<uint8_t>(Occ3dClass::kSidewalk));
  EXPECT_EQ(LabelAt(g, 30.1, 20.0, 0.0), static_cast<uint8_t>(Occ3dClass::kTerrain));
  // Solids fill their volume: the house from the ground to the top of the grid.
  for (double z : {0.0, 1.0, 3.0, 5.3}) EXPECT_EQ(LabelAt(g, 14.1, 14.1, z), static_cast<uint8_t>(Occ3dClass::kManmade)) << z;
  EXPECT_EQ(LabelAt(g, 14.1, 9.9, 1.0), kFreeLabel) << "0.3 m in front of the facade";
  EXPECT_EQ(LabelAt(g, 14.1, 10.3, 1.0), static_cast<uint8_t>(Occ3dClass::kManmade));
  // The car body (x 10.05..14.55, y -2.625..-0.775) up to 1.5 m; free above.
  EXPECT_EQ(LabelAt(g, 12.3, -1.7, 0.5), static_cast<uint8_t>(Occ3dClass::kCar));
  EXPECT_EQ(LabelAt(g, 12.3, -1.7, 0.0), static_cast<uint8_t>(Occ3dClass::kDriveableSurface)) << "road under the body";
  EXPECT_EQ(LabelAt(g, 13.7, -2.5, 0.0), static_cast<uint8_t>(Occ3dClass::kCar)) << "a wheel wins over the road";
  EXPECT_EQ(LabelAt(g, 12.3, -1.7, 1.9), kFreeLabel);
  EXPECT_EQ(LabelAt(g, 12.3, -0.3, 0.5), kFreeLabel);
  EXPECT_EQ(LabelAt(g, 7.1, 5.1, 1.0), static_cast<uint8_t>(Occ3dClass::kPedestrian));
  EXPECT_EQ(LabelAt(g, -18.0, 1.8, 2.5), static_cast<uint8_t>(Occ3dClass::kBus));
  EXPECT_EQ(LabelAt(g, 30.1, 2.5, 0.7), static_cast<uint8_t>(Occ3dClass::kCar)) << "parked prop";
  EXPECT_EQ(LabelAt(g, 6.0, -3.0, 0.3), static_cast<uint8_t>(Occ3dClass::kTrafficCone));
  EXPECT_EQ(LabelAt(g, -14.1, -9.0, 0.9), static_cast<uint8_t>(Occ3dClass::kVegetation));
  // The grid follows the ego: turned by 90 degrees, the house is to the right.
  WorldState turned = testing::TestState();
  turned.ego.X_WE.yaw = kPi / 2;
  street.scene.Update(turned);
  const OccupancyGrid g2 = Voxeliser().Voxelise(street.scene);
  EXPECT_EQ(LabelAt(g2, 14.1, -14.1, 2.0), static_cast<uint8_t>(Occ3dClass::kManmade));
  EXPECT_EQ(LabelAt(g2, 14.1, 14.1, 2.0), kFreeLabel);
}

TEST(Voxeliser, VoxelBehindAWallIsOutsideTheCameraMask) {
  const testing::StreetRenderScene street(/*wall_x=*/20.2, testing::EgoOnlyState());
  const Voxeliser vox;
  const Occ3dLabels labels = vox.Compute(street.scene, NuScenesRig());
  const OccGridSpec& spec = labels.semantics.spec;
  auto mask_at = [&](const std::vector<uint8_t>& m, double x, double y, double z) {
    int i, j, k;
    EXPECT_TRUE(spec.VoxelOf(x, y, z, &i, &j, &k));
    return m[spec.Index(i, j, k)];
  };
  // In plain view: free space 10 m ahead and the wall's face itself.
  EXPECT_EQ(mask_at(labels.mask_camera, 10.1, 0.1, 1.1), 1);
  EXPECT_EQ(mask_at(labels.mask_camera, 20.3, 0.1, 1.1), 1);
  EXPECT_EQ(mask_at(labels.mask_camera, 10.1, 0.1, 0.0), 1) << "road ahead";
  // Behind the wall (x > 21.2): hidden from every camera and from the lidar.
  EXPECT_EQ(mask_at(labels.mask_camera, 25.1, 0.1, 1.1), 0);
  EXPECT_EQ(mask_at(labels.mask_camera, 30.1, -10.1, 0.0), 0);
  EXPECT_EQ(mask_at(labels.mask_lidar, 25.1, 0.1, 1.1), 0);
  EXPECT_EQ(mask_at(labels.mask_lidar, 10.1, 0.1, 1.1), 1);
  // Inside the wall beyond its face: occupied but not observed.
  EXPECT_EQ(LabelAt(labels.semantics, 21.0, 0.1, 1.1), static_cast<uint8_t>(Occ3dClass::kManmade));
  EXPECT_EQ(mask_at(labels.mask_camera, 21.0, 0.1, 1.1), 0);
  // Under the road surface nothing is observed.
  EXPECT_EQ(mask_at(labels.mask_camera, 10.1, 0.1, -0.7), 0);
  // The lidar sees behind the ego where no camera looks down steeply: its
  // mask and the camera mask differ.
  EXPECT_NE(labels.mask_lidar, labels.mask_camera);
  // Separately cast masks equal the parallel ones.
  EXPECT_EQ(vox.CameraMask(labels.semantics, NuScenesRig()), labels.mask_camera);
  EXPECT_EQ(vox.LidarMask(labels.semantics), labels.mask_lidar);
  VoxeliserConfig bad;
  bad.lidar_beams = 0;
  EXPECT_THROW(Voxeliser{bad}, std::invalid_argument);
}

// A point on a rendered surface, back-projected with the intrinsics,
// extrinsics and depth, lands in a voxel labelled with the pixel's class.
TEST(Voxeliser, ProjectionConsistencyWithRenderedViews) {
  const testing::StreetRenderScene street;
  const CameraRig rig = NuScenesRig().Scaled(480, 270);
  Rasteriser raster;
  const auto views = raster.Render(street.scene, rig);
  const OccupancyGrid g = Voxeliser().Voxelise(street.scene);
  long sampled = 0, agree = 0;
  std::map<int, long> misses;
  for (const CameraImages& im : views) {
    const PinholeIntrinsics& K = im.intrinsics;
    for (int v = 1; v < im.height; v += 3) {
      for (int u = 1; u < im.width; u += 3) {
        const size_t p = static_cast<size_t>(v) * im.width + u;
        const double z = im.depth_m[p];
        if (z <= 0) continue;
        const Vec3 p_C((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
        const Vec3 p_E = im.X_EC * p_C;
        int i, j, k;
        if (!g.spec.VoxelOf(p_E.x(), p_E.y(), p_E.z(), &i, &j, &k)) continue;
        ++sampled;
        if (g.at(i, j, k) == im.semantic[p]) ++agree; else ++misses[im.semantic[p] * 100 + g.at(i, j, k)];
      }
    }
  }
  ASSERT_GT(sampled, 20000);
  std::string detail;
  for (auto [c, n] : misses) {
    detail += std::string(Occ3dClassName(static_cast<Occ3dClass>(c / 100))) + "->" +
              std::string(Occ3dClassName(static_cast<Occ3dClass>(c % 100))) + ":" + std::to_string(n) + " ";
  }
  std::printf("projection consistency: %ld of %ld sampled pixels (%.2f %%)\n", agree, sampled, 100.0 * agree / sampled);
  EXPECT_GE(static_cast<double>(agree) / sampled, 0.99) << agree << " of " << sampled << "; misses (pixel->voxel) " << detail;
}

}  // namespace
}  // namespace occloop
