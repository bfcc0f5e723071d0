#include "render/voxeliser.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "render/rasteriser.h"
#include "tests/render/test_scene.h"

namespace occloop {
namespace {

uint8_t LabelAt(const OccupancyGrid& g, double x, double y, double z) {
  int i, j, k;
  if (!g.spec.VoxelOf(x, y, z, &i, &j, &k)) return 255;
  return g.at(i, j, k);
}

TEST(Voxeliser, GroundLayerAndSolids) {
  const StaticMap map = testing::TestStreet();
  RenderScene scene(map, SceneConfig{});
  scene.Update(testing::TestState());
  const OccupancyGrid g = Voxeliser().Voxelise(scene);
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
  scene.Update(turned);
  const OccupancyGrid g2 = Voxeliser().Voxelise(scene);
  EXPECT_EQ(LabelAt(g2, 14.1, -14.1, 2.0), static_cast<uint8_t>(Occ3dClass::kManmade));
  EXPECT_EQ(LabelAt(g2, 14.1, 14.1, 2.0), kFreeLabel);
}

TEST(Voxeliser, VoxelBehindAWallIsOutsideTheCameraMask) {
  const StaticMap map = testing::TestStreet(/*wall_x=*/20.2);
  RenderScene scene(map, SceneConfig{});
  WorldState s;
  s.ego.X_WE = Pose2(testing::kEgoX, testing::kEgoY, 0.0);
  scene.Update(s);
  const Voxeliser vox;
  const Occ3dLabels labels = vox.Compute(scene, NuScenesRig());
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
  const StaticMap map = testing::TestStreet();
  RenderScene scene(map, SceneConfig{});
  scene.Update(testing::TestState());
  const CameraRig rig = NuScenesRig().Scaled(480, 270);
  Rasteriser raster;
  const auto views = raster.Render(scene, rig);
  const OccupancyGrid g = Voxeliser().Voxelise(scene);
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
