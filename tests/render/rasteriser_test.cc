#include "render/rasteriser.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "render/contact_sheet.h"
#include "render/voxeliser.h"
#include "fixtures/street_scene.h"
#include "tests/render/street_render_scene.h"

namespace occloop {
namespace {

// Depth of a known wall and of the flat road, against hand-computed values.
TEST(Rasteriser, DepthOfWallAndGroundWithinOnePercent) {
  const testing::StreetRenderScene street(/*wall_x=*/20.2, testing::EgoOnlyState());
  Rasteriser raster;
  const CameraRig rig = NuScenesRig().Scaled(400, 225);
  const CameraSpec& front = rig.cameras[0];
  ASSERT_EQ(front.name, "CAM_FRONT");
  const CameraImages im = raster.RenderCamera(street.scene, front, street.scene.X_SE());
  ASSERT_EQ(im.depth_m.size(), 400u * 225u);
  const PinholeIntrinsics& K = front.intrinsics;
  // The wall face is at ego x = 20.2, the camera at x = 1.70 looking along +x.
  const int u = 200, v_wall = 60;
  const double wall = im.depth_m[v_wall * 400 + u];
  EXPECT_NEAR(wall, 20.2 - 1.70, 0.01 * 18.5);
  EXPECT_NEAR(wall, 18.5, 1e-3) << "float depth pass should be exact";
  EXPECT_EQ(im.semantic[v_wall * 400 + u], static_cast<uint8_t>(Occ3dClass::kManmade));
  // Road below the horizon: z_C = h * fy / (v - cy) for a level camera at height h = 1.51.
  for (int v : {160, 190, 220}) {
    const double expect = 1.51 * K.fy / (v - K.cy);
    ASSERT_LT(expect, 18.0);
    EXPECT_NEAR(im.depth_m[v * 400 + u], expect, 0.01 * expect) << "row " << v;
    EXPECT_EQ(im.semantic[v * 400 + u], static_cast<uint8_t>(Occ3dClass::kDriveableSurface)) << "row " << v;
  }
  // The rear camera sees sky above the horizon: no surface.
  const CameraImages back = raster.RenderCamera(street.scene, rig.cameras[3], street.scene.X_SE());
  EXPECT_EQ(back.depth_m[0], 0.0f);
  EXPECT_EQ(back.semantic[0], kFreeLabel);
  EXPECT_GT(im.culled_objects, 0) << "frustum culling left everything in";
}

TEST(Rasteriser, DeterministicBytesAndShading) {
  const testing::StreetRenderScene street;
  const CameraRig rig = NuScenesRig().Scaled(352, 198);
  Rasteriser a;
  const auto first = a.Render(street.scene, rig);
  const auto second = a.Render(street.scene, rig);
  Rasteriser b;
  const auto third = b.Render(street.scene, rig);
  ASSERT_EQ(first.size(), 6u);
  for (size_t c = 0; c < 6; ++c) {
    EXPECT_EQ(first[c].rgb, second[c].rgb) << first[c].camera_name;
    EXPECT_EQ(first[c].rgb, third[c].rgb) << first[c].camera_name;
    EXPECT_EQ(first[c].depth_m, third[c].depth_m) << first[c].camera_name;
    EXPECT_EQ(first[c].semantic, third[c].semantic) << first[c].camera_name;
  }
  // RGB only: the same RGB bytes, no depth or class images.
  RasteriserConfig rgb_config;
  rgb_config.rgb_only = true;
  Rasteriser c(rgb_config);
  const auto rgb_only = c.Render(street.scene, rig);
  for (size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(rgb_only[k].rgb, first[k].rgb) << first[k].camera_name;
    EXPECT_TRUE(rgb_only[k].depth_m.empty());
    EXPECT_TRUE(rgb_only[k].semantic.empty());
  }
  // Lit: the sunlit and shaded sides of the house differ in brightness even
  // though the facade has one colour. CAM_FRONT_LEFT sees its south and west faces.
  const CameraImages& fl = first[5];
  std::set<int> greys;
  for (size_t i = 0; i < fl.semantic.size(); ++i) {
    if (fl.semantic[i] == static_cast<uint8_t>(Occ3dClass::kManmade)) greys.insert(fl.rgb[3 * i] / 8);
  }
  EXPECT_GE(greys.size(), 2u);
  // Every class present in the scene appears in some view.
  std::set<int> seen;
  for (const auto& im : first) for (uint8_t s : im.semantic) seen.insert(s);
  for (Occ3dClass c : {Occ3dClass::kBus, Occ3dClass::kCar, Occ3dClass::kPedestrian, Occ3dClass::kTruck,
                       Occ3dClass::kMotorcycle, Occ3dClass::kTrafficCone, Occ3dClass::kDriveableSurface,
                       Occ3dClass::kSidewalk, Occ3dClass::kTerrain, Occ3dClass::kManmade, Occ3dClass::kVegetation}) {
    EXPECT_TRUE(seen.count(static_cast<int>(c))) << Occ3dClassName(c) << " never rendered";
  }
  // The contact sheet: three views, the BEV, three views.
  const Occ3dLabels labels = Voxeliser().Compute(street.scene, NuScenesRig());
  const RgbImage sheet = ContactSheet(first, labels.semantics, &labels.mask_camera);
  EXPECT_EQ(sheet.width, 3 * 352);
  EXPECT_EQ(sheet.height, 2 * 198 + 400);
  const std::string sheet_path = ::testing::TempDir() + "/occloop_sheet.png";
  WritePng(sheet_path, sheet);
  EXPECT_TRUE(std::filesystem::file_size(sheet_path) > 10000);
  if (const char* dir = std::getenv("OCCLOOP_RENDER_TEST_OUT")) {
    WritePng(std::string(dir) + "/sheet.png", sheet);
    for (const auto& im : first) {
      WriteRgbImage(std::string(dir) + "/" + im.camera_name + ".png", im);
      WriteSemanticPng(std::string(dir) + "/" + im.camera_name + "_sem.png", im);
      WriteDepthPngMm(std::string(dir) + "/" + im.camera_name + "_depth.png", im);
    }
  }
}

}  // namespace
}  // namespace occloop
