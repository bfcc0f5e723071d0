// Metric throughput on 200 x 200 x 16 Occ3D grids: mIoU accumulation and
// RayIoU (14 040 rays x 8 origins, prediction and ground truth) per sample.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "metrics/occupancy.h"
#include "metrics/ray_iou.h"

namespace occloop {
namespace {

/// A plausible scene: ground (driveable surface) at z index 2, buildings
/// along both sides, a few cars; the prediction perturbs 10 % of the labels.
std::vector<uint8_t> Scene(uint32_t seed, bool perturb) {
  const OccGridSpec& g = Occ3dGrid();
  std::vector<uint8_t> v(g.num_voxels(), kFreeLabel);
  for (int i = 0; i < g.nx; ++i)
    for (int j = 0; j < g.ny; ++j) {
      v[g.Index(i, j, 2)] = 11;
      if (j < 40 || j > 160)
        for (int k = 3; k < 12; ++k) v[g.Index(i, j, k)] = 15;
    }
  for (int c = 0; c < 20; ++c)
    for (int i = 10 * c; i < 10 * c + 10; ++i)
      for (int j = 90; j < 95; ++j)
        for (int k = 3; k < 7; ++k) v[g.Index(i, j, k)] = 4;
  if (perturb) {
    std::mt19937 rng(seed);
    for (auto& x : v)
      if (rng() % 10 == 0) x = static_cast<uint8_t>(rng() % 18);
  }
  return v;
}

void BM_MeanIoUSample(benchmark::State& state) {
  const auto gt = Scene(1, false), pred = Scene(2, true);
  const std::vector<uint8_t> mask(gt.size(), 1);
  OccupancyConfusion c;
  for (auto _ : state) {
    c.Add(pred, gt, &mask);
    benchmark::DoNotOptimize(c.count(4, 4));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MeanIoUSample)->Unit(benchmark::kMillisecond);

void BM_RayIoUSample(benchmark::State& state) {
  const auto gt = Scene(1, false), pred = Scene(2, true);
  std::vector<Vec3> origins;
  for (int i = 0; i < 8; ++i) origins.push_back(NuScenesLidarOrigin_E() + Vec3(4.0 * i - 14.0, 0, 0));
  RayIoUAccumulator acc;
  for (auto _ : state) {
    acc.AddSample(pred, gt, origins);
    benchmark::DoNotOptimize(acc.gt_count(15));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RayIoUSample)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace occloop

BENCHMARK_MAIN();
