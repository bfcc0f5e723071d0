// mIoU / IoU over a confusion matrix summed over the set, and RayIoU.
#include "metrics/occupancy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "metrics/ray_iou.h"

namespace occloop {
namespace {

TEST(OccupancyTest, HandComputedIoUs) {
  OccupancyConfusion c;
  c.Add(std::vector<uint8_t>{4, 7, 7, 4, 11, 17}, std::vector<uint8_t>{4, 4, 7, 17, 11, 17});
  const auto iou = c.ClassIoU();
  EXPECT_DOUBLE_EQ(iou[4], 1.0 / 3.0);   // TP 1, FN 1 (as pedestrian), FP 1 (on free)
  EXPECT_DOUBLE_EQ(iou[7], 0.5);         // TP 1, FP 1
  EXPECT_DOUBLE_EQ(iou[11], 1.0);
  EXPECT_TRUE(std::isnan(iou[0]));       // absent in both: ignored
  EXPECT_DOUBLE_EQ(c.MeanIoU(), (1.0 / 3.0 + 0.5 + 1.0) / 3.0);
  EXPECT_DOUBLE_EQ(c.GeometricIoU(), 0.8);  // occupied: TP 4, FP 1, FN 0
  EXPECT_EQ(c.count(4, 7), 1u);
}

TEST(OccupancyTest, AbsentClassIgnoredButFalsePositiveClassCounts) {
  OccupancyConfusion c;
  c.Add(std::vector<uint8_t>{4, 17}, std::vector<uint8_t>{4, 17});
  EXPECT_DOUBLE_EQ(c.MeanIoU(), 1.0);  // only car occurs
  OccupancyConfusion d;
  d.Add(std::vector<uint8_t>{4, 1}, std::vector<uint8_t>{4, 17});  // barrier predicted, never in GT
  EXPECT_DOUBLE_EQ(d.ClassIoU()[1], 0.0);
  EXPECT_DOUBLE_EQ(d.MeanIoU(), 0.5);
}

TEST(OccupancyTest, MaskSelectsVoxels) {
  OccupancyConfusion c;
  const std::vector<uint8_t> mask = {1, 0, 1, 0, 1, 1};
  c.Add(std::vector<uint8_t>{4, 7, 7, 4, 11, 17}, std::vector<uint8_t>{4, 4, 7, 17, 11, 17}, &mask);
  EXPECT_DOUBLE_EQ(c.MeanIoU(), 1.0);
  EXPECT_DOUBLE_EQ(c.GeometricIoU(), 1.0);
}

TEST(OccupancyTest, SummedOverTheSetNotAveragedPerSample) {
  OccupancyConfusion c;
  c.Add(std::vector<uint8_t>{4}, std::vector<uint8_t>{4});                     // IoU 1 alone
  c.Add(std::vector<uint8_t>{17, 17, 17}, std::vector<uint8_t>{4, 4, 4});      // IoU 0 alone
  EXPECT_DOUBLE_EQ(c.ClassIoU()[4], 0.25);  // 1 / (1 + 3), not (1 + 0) / 2
  EXPECT_EQ(c.samples(), 2);
}

TEST(OccupancyTest, BadLabelNamesValueAndVoxelAndLeavesCountsUnchanged) {
  OccupancyConfusion c;
  try {
    c.Add(std::vector<uint8_t>{4, 18}, std::vector<uint8_t>{4, 4});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "OccupancyConfusion::Add: labels must be in 0..17, got prediction 18 at voxel 1");
  }
  EXPECT_EQ(c.count(4, 4), 0u);
  EXPECT_THROW(c.Add(std::vector<uint8_t>{4}, std::vector<uint8_t>{4, 4}), std::invalid_argument);
}

// The counts equal a voxel-by-voxel count whatever the mix of all-free
// eight-voxel runs, masked-off runs, partial masks and mask values > 1.
TEST(OccupancyTest, CountsEqualANaiveCountOnGridsWithFreeRuns) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const size_t n = 1000 + rng() % 77;  // not a multiple of 8
    std::vector<uint8_t> pred(n, kFreeLabel), gt(n, kFreeLabel), mask(n, 1);
    for (size_t i = 0; i < n; ++i) {
      if (rng() % 5 == 0) pred[i] = static_cast<uint8_t>(rng() % 18);
      if (rng() % 5 == 0) gt[i] = static_cast<uint8_t>(rng() % 18);
      if (rng() % 4 == 0) mask[i] = static_cast<uint8_t>(rng() % 3);  // 0, 1 or 2
    }
    for (size_t i = 0; i < n; i += 97) std::fill_n(mask.begin() + i, std::min<size_t>(24, n - i), 0);
    for (size_t i = 40; i < n; i += 131) {
      std::fill_n(pred.begin() + i, std::min<size_t>(32, n - i), kFreeLabel);
      std::fill_n(gt.begin() + i, std::min<size_t>(32, n - i), kFreeLabel);
      std::fill_n(mask.begin() + i, std::min<size_t>(32, n - i), 1);
    }
    for (const bool masked : {true, false}) {
      OccupancyConfusion c;
      c.Add(pred, gt, masked ? &mask : nullptr);
      std::array<uint64_t, kNumOcc3dClasses * kNumOcc3dClasses> want{};
      for (size_t i = 0; i < n; ++i)
        if (!masked || mask[i] != 0) ++want[gt[i] * kNumOcc3dClasses + pred[i]];
      for (int g = 0; g < kNumOcc3dClasses; ++g)
        for (int p = 0; p < kNumOcc3dClasses; ++p)
          ASSERT_EQ(c.count(g, p), want[g * kNumOcc3dClasses + p]) << trial << " " << masked << " " << g << " " << p;
    }
  }
}

TEST(OccupancyTest, ForecastPerHorizonAndAverage) {
  ForecastAccumulator f;
  const std::vector<uint8_t> gt = {4, 4, 17, 17};
  const std::vector<uint8_t> p1 = {4, 4, 17, 17}, p2 = {4, 17, 17, 17}, p3 = {17, 17, 4, 17};
  f.Add({&p1, &p2, &p3}, {&gt, &gt, &gt});
  EXPECT_DOUBLE_EQ(f.MeanIoUAt(0), 1.0);
  EXPECT_DOUBLE_EQ(f.MeanIoUAt(1), 0.5);
  EXPECT_DOUBLE_EQ(f.MeanIoUAt(2), 0.0);
  EXPECT_DOUBLE_EQ(f.AvgMeanIoU(), 0.5);
  EXPECT_DOUBLE_EQ(f.IoUAt(2), 0.0);
  EXPECT_THROW(f.Add({&p1, nullptr, &p3}, {&gt, &gt, &gt}), std::invalid_argument);
  const nlohmann::json j = f.ToJson();
  EXPECT_EQ(j["miou_avg"], 0.5);
}

// ---- RayIoU ----

TEST(RayIoUTest, SparseOccRaySet) {
  const std::vector<double> pitch = SparseOccRayPitches();
  ASSERT_EQ(pitch.size(), 39u);
  EXPECT_DOUBLE_EQ(pitch[0], -kPi / 4);
  EXPECT_GE(pitch.back(), 0.21);
  EXPECT_LT(pitch[pitch.size() - 2], 0.21);
  const auto& dirs = SparseOccRayDirections();
  ASSERT_EQ(dirs.size(), 14040u);
  EXPECT_NEAR(std::hypot(dirs[5][0], dirs[5][1], dirs[5][2]), 1.0, 1e-6);
  EXPECT_NEAR(dirs[90][1], std::cos(kPi / 4), 1e-6);  // pitch -pi/4, azimuth 90 deg
}

TEST(RayIoUTest, OriginsFilteredAndEightChosenEvenly) {
  std::vector<Vec3> o;
  for (int i = 0; i < 10; ++i) o.emplace_back(i, 0, 1.8);
  o.insert(o.begin() + 3, Vec3(50, 0, 1.8));  // outside |x| < 39
  const std::vector<Vec3> s = SelectRayOrigins(o);
  ASSERT_EQ(s.size(), 8u);
  // round(linspace(0, 9, 8)) = 0, 1, 3, 4, 5, 6, 8, 9
  const double expect[] = {0, 1, 3, 4, 5, 6, 8, 9};
  for (int i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(s[i].x(), expect[i]) << i;
}

OccGridSpec TinyGrid() {
  OccGridSpec g;
  g.x_min_m = -4; g.x_max_m = 4; g.y_min_m = -4; g.y_max_m = 4; g.z_min_m = -0.8; g.z_max_m = 0.8;
  g.nx = 20; g.ny = 20; g.nz = 4;
  return g;
}

TEST(RayIoUTest, WallAtAKnownDistance) {
  const OccGridSpec g = TinyGrid();
  std::vector<uint8_t> labels(g.num_voxels(), kFreeLabel);
  for (int j = 0; j < g.ny; ++j)
    for (int k = 0; k < g.nz; ++k) labels[g.Index(15, j, k)] = 15;  // wall x in [2.0, 2.4)
  std::vector<RayHit> hits;
  CastRays(labels, g, Vec3(0.1, 0.1, 0.1), {{1, 0, 0}, {-1, 0, 0}, {0, 0, 1}}, &hits);
  ASSERT_EQ(hits.size(), 3u);
  EXPECT_EQ(hits[0].label, 15);
  EXPECT_NEAR(hits[0].distance_m, 2.3, 1e-5);  // leaves the wall voxel at x = 2.4
  EXPECT_EQ(hits[1].label, kFreeLabel);
  EXPECT_NEAR(hits[1].distance_m, 4.1, 1e-5);  // leaves the grid at x = -4
  EXPECT_EQ(hits[2].label, kFreeLabel);
  EXPECT_NEAR(hits[2].distance_m, 0.7, 1e-5);  // leaves the grid at z = 0.8
  // The occupied voxel the ray starts in is hit at its own exit.
  std::vector<uint8_t> inside(g.num_voxels(), kFreeLabel);
  inside[g.Index(10, 10, 2)] = 4;  // x, y in [0, 0.4), z in [0, 0.4)
  CastRays(inside, g, Vec3(0.1, 0.1, 0.1), {{1, 0, 0}}, &hits);
  EXPECT_EQ(hits[0].label, 4);
  EXPECT_NEAR(hits[0].distance_m, 0.3, 1e-5);
}

TEST(RayIoUTest, EveryRayAgainstAnalyticWallOnTheOcc3dGrid) {
  const OccGridSpec& g = Occ3dGrid();
  std::vector<uint8_t> gt(g.num_voxels(), kFreeLabel);
  for (int j = 0; j < g.ny; ++j)
    for (int k = 0; k < g.nz; ++k) gt[g.Index(150, j, k)] = 15;  // wall x in [20, 20.4)
  const Vec3 o = NuScenesLidarOrigin_E();
  std::vector<RayHit> hits;
  const auto& dirs = SparseOccRayDirections();
  CastRays(gt, g, o, dirs, &hits);
  int checked = 0;
  for (size_t r = 0; r < dirs.size(); ++r) {
    const double dx = dirs[r][0], dy = dirs[r][1], dz = dirs[r][2];
    if (dx <= 1e-3) {
      EXPECT_EQ(hits[r].label, kFreeLabel) << r;
      continue;
    }
    auto inside_at = [&](double x, double margin) {
      const double t = (x - o.x()) / dx;
      const double y = o.y() + t * dy, z = o.z() + t * dz;
      return std::abs(y) < 40 - margin && z > -1 + margin && z < 5.4 - margin;
    };
    if (inside_at(20.0, 0.05) && inside_at(20.4, 0.05)) {
      // The ray enters the wall's first voxel through x = 20 and leaves it
      // through whichever of its faces comes first.
      const double t0 = (20.0 - o.x()) / dx;
      const double y0 = o.y() + t0 * dy, z0 = o.z() + t0 * dz;
      const double jy = std::floor((y0 + 40) / 0.4), kz = std::floor((z0 + 1) / 0.4);
      const double y_face = -40 + 0.4 * (dy >= 0 ? jy + 1 : jy), z_face = -1 + 0.4 * (dz >= 0 ? kz + 1 : kz);
      double exit_t = (20.4 - o.x()) / dx;
      if (dy != 0) exit_t = std::min(exit_t, (y_face - o.y()) / dy);
      if (dz != 0) exit_t = std::min(exit_t, (z_face - o.z()) / dz);
      EXPECT_EQ(hits[r].label, 15) << r;
      // 1 mm: like SparseOcc, the marcher takes its direction from float32 end
      // points 1 m from a float32 origin (~1e-5 rad), amplified at grazing faces.
      EXPECT_NEAR(hits[r].distance_m, exit_t, 1e-3) << r;
      ++checked;
    } else if (!inside_at(20.0, -0.05)) {
      EXPECT_EQ(hits[r].label, kFreeLabel) << r;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(RayIoUTest, ScoresOfAWallPrediction) {
  const OccGridSpec& g = Occ3dGrid();
  auto wall = [&](int i, uint8_t cls) {
    std::vector<uint8_t> v(g.num_voxels(), kFreeLabel);
    for (int j = 0; j < g.ny; ++j)
      for (int k = 0; k < g.nz; ++k) v[g.Index(i, j, k)] = cls;
    return v;
  };
  const std::vector<Vec3> origins = {NuScenesLidarOrigin_E()};
  const auto gt = wall(150, 15);
  {
    RayIoUAccumulator acc;
    acc.AddSample(gt, gt, origins);
    EXPECT_DOUBLE_EQ(acc.RayIoU(), 1.0);  // only manmade occurs: NaN-mean of 3 ones
    EXPECT_GT(acc.gt_count(15), 1000u);
  }
  {
    RayIoUAccumulator acc;
    acc.AddSample(wall(150, 16), gt, origins);  // right place, wrong class
    EXPECT_DOUBLE_EQ(acc.RayIoU(), 0.0);
    EXPECT_EQ(acc.pred_count(16), acc.gt_count(15));
  }
  {
    // Wall predicted 3 voxels (1.2 m) too far: the entry points differ by
    // >= 1.2 m, so few rays (those leaving the first voxel early in the ground
    // truth's favour) are within 1 m, more within 2 m and 4 m.
    RayIoUAccumulator acc;
    acc.AddSample(wall(153, 15), gt, origins);
    EXPECT_LT(acc.RayIoUAt(0), 0.05);
    EXPECT_GT(acc.RayIoUAt(1), acc.RayIoUAt(0));
    EXPECT_GT(acc.RayIoUAt(2), acc.RayIoUAt(1));
    EXPECT_NEAR(acc.RayIoU(), (acc.RayIoUAt(0) + acc.RayIoUAt(1) + acc.RayIoUAt(2)) / 3, 1e-12);
  }
}

}  // namespace
}  // namespace occloop
