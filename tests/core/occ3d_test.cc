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

TEST(Occ3d, CoarserGridHasItsOwnVoxelHeight) {
  const OccGridSpec g = CoarserGrid(Occ3dGrid(), 100, 100, 16);
  EXPECT_DOUBLE_EQ(g.voxel_size_m, 0.8);
  EXPECT_DOUBLE_EQ(g.dz_m(), 0.4);
  int i, j, k;
  ASSERT_TRUE(g.VoxelOf(0.1, -0.1, -0.5, &i, &j, &k));
  EXPECT_EQ(i, 50);
  EXPECT_EQ(j, 49);
  EXPECT_EQ(k, 1);  // z -1.0 .. -0.6 is layer 0, -0.6 .. -0.2 layer 1
  double x, y, z;
  g.VoxelCenter(0, 0, 15, &x, &y, &z);
  EXPECT_DOUBLE_EQ(x, -39.6);
  EXPECT_DOUBLE_EQ(z, 5.2);
  EXPECT_THROW(CoarserGrid(Occ3dGrid(), 30, 30, 16), std::invalid_argument);
  EXPECT_THROW(CoarserGrid(Occ3dGrid(), 100, 50, 16), std::invalid_argument);
}

TEST(Occ3d, PoolLabelsTakesTheMajorityOccupiedClassAboveTheFraction) {
  const OccGridSpec& fine = Occ3dGrid();
  const OccGridSpec coarse = CoarserGrid(fine, 50, 50, 4);  // 4 x 4 x 4 voxels per cell: 64
  std::vector<uint8_t> labels(fine.num_voxels(), kFreeLabel);
  const uint8_t car = static_cast<uint8_t>(Occ3dClass::kCar), bus = static_cast<uint8_t>(Occ3dClass::kBus);
  // Cell (0, 0, 0): 15 car voxels and 1 bus voxel: 16 / 64 = 25 % occupied, car the majority.
  int n = 0;
  for (int i = 0; i < 4 && n < 16; ++i)
    for (int j = 0; j < 4 && n < 16; ++j)
      for (int k = 0; k < 4 && n < 16; ++k, ++n) labels[fine.Index(i, j, k)] = n == 0 ? bus : car;
  // Cell (1, 0, 0): 2 bus + 2 car voxels (a tie: the lower id, bus = 3 < car = 4), 4 / 64 occupied.
  labels[fine.Index(4, 0, 0)] = car;
  labels[fine.Index(4, 0, 1)] = car;
  labels[fine.Index(5, 0, 0)] = bus;
  labels[fine.Index(5, 1, 0)] = bus;
  const auto any = PoolLabels(labels, fine, coarse, 0.0);
  EXPECT_EQ(any[coarse.Index(0, 0, 0)], car);
  EXPECT_EQ(any[coarse.Index(1, 0, 0)], bus);
  EXPECT_EQ(any[coarse.Index(2, 0, 0)], kFreeLabel);
  const auto quarter = PoolLabels(labels, fine, coarse, 0.25);
  EXPECT_EQ(quarter[coarse.Index(0, 0, 0)], car);
  EXPECT_EQ(quarter[coarse.Index(1, 0, 0)], kFreeLabel);  // 4 / 64 < 25 %
  // Back to the fine grid: every voxel of cell (0, 0, 0) is car, of (1, 0, 0) free.
  const auto back = UnpoolLabels(quarter, coarse, fine);
  ASSERT_EQ(back.size(), fine.num_voxels());
  EXPECT_EQ(back[fine.Index(3, 3, 3)], car);
  EXPECT_EQ(back[fine.Index(0, 0, 0)], car);
  EXPECT_EQ(back[fine.Index(4, 0, 0)], kFreeLabel);
  EXPECT_EQ(back[fine.Index(0, 0, 4)], kFreeLabel);
  EXPECT_THROW(PoolLabels(std::vector<uint8_t>(10, 0), fine, coarse), std::invalid_argument);
  EXPECT_THROW(UnpoolLabels(std::vector<uint8_t>(10, 0), coarse, fine), std::invalid_argument);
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
