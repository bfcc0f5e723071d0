#include "core/occ3d.h"

#include <gtest/gtest.h>

#include "core/static_map.h"

namespace occloop {
namespace {

TEST(Occ3d, NamesAndGrid) {
  EXPECT_EQ(Occ3dClassName(Occ3dClass::kDriveableSurface), "driveable_surface");
  EXPECT_EQ(Occ3dClassFromName("traffic_cone"), Occ3dClass::kTrafficCone);
  EXPECT_FALSE(Occ3dClassFromName("tree").has_value());
  const OccGridSpec& g = Occ3dGrid();
  EXPECT_NO_THROW(g.Validate());
  EXPECT_EQ(g.num_voxels(), 640000u);
  int i, j, k;
  ASSERT_TRUE(g.VoxelOf(0.1, -0.1, 0.0, &i, &j, &k));
  EXPECT_EQ(i, 100);
  EXPECT_EQ(j, 99);
  EXPECT_EQ(k, 2);
  EXPECT_FALSE(g.VoxelOf(40.0, 0, 0, &i, &j, &k));
  EXPECT_EQ(g.Index(1, 0, 0), 200u * 16u);
  OccGridSpec bad;
  bad.nz = 15;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

TEST(StaticMap, DrivableRasterMatchesPolygon) {
  MapArea lane{"l0", MapAreaKind::kLane, {{0, 0}, {100, 0}, {100, 3.2}, {0, 3.2}}, 0.0};
  MapArea walk{"s0", MapAreaKind::kSidewalk, {{0, 3.2}, {100, 3.2}, {100, 5}, {0, 5}}, 0.0};
  const StaticMap map({lane, walk}, {}, Polyline2({{0, 1.6}, {100, 1.6}}));
  EXPECT_TRUE(map.IsDrivable({50, 1.6}));
  EXPECT_TRUE(map.IsDrivable({0.3, 0.3}));
  EXPECT_FALSE(map.IsDrivable({50, 4.0}));
  EXPECT_FALSE(map.IsDrivable({-5, 1}));
  EXPECT_TRUE(PointInPolygon(lane.polygon_W, {1, 1}));
}

}  // namespace
}  // namespace occloop
