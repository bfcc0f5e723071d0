// Rendering and voxelisation throughput on the test street of
// fixtures/street_scene.h:  build-*/bench/render/bench_render
#include <chrono>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/npz.h"
#include "render/rasteriser.h"
#include "render/voxeliser.h"
#include "fixtures/street_scene.h"

namespace occloop {
namespace {

struct Fixture {
  StaticMap map = testing::TestStreet();
  RenderScene scene{map, SceneConfig{}};
  Fixture() { scene.Update(testing::TestState()); }
};

Fixture& F() {
  static Fixture f;
  return f;
}

Rasteriser& R() {
  static Rasteriser r;
  return r;
}

void BM_SixViewsRgbOnly(benchmark::State& state) {
  static Rasteriser rgb_only([] {
    RasteriserConfig c;
    c.rgb_only = true;
    return c;
  }());
  const CameraRig rig = NuScenesRig().Scaled(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<CameraImages> views;
  rgb_only.Render(F().scene, rig, &views);
  for (auto _ : state) rgb_only.Render(F().scene, rig, &views);
}
BENCHMARK(BM_SixViewsRgbOnly)->Args({352, 128})->Args({1600, 900})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SixViews(benchmark::State& state) {
  const CameraRig rig = NuScenesRig().Scaled(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<CameraImages> views;
  R().Render(F().scene, rig, &views);  // upload, size the buffers
  for (auto _ : state) R().Render(F().scene, rig, &views);
  state.counters["Mpix/s"] = benchmark::Counter(6.0 * state.range(0) * state.range(1) * state.iterations() / 1e6,
                                                benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SixViews)->Args({352, 128})->Args({1600, 900})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FillRate(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  double rate = 0;
  for (auto _ : state) rate = R().MeasureFillRate(w, h, 20);
  state.counters["Mpix/s"] = rate / 1e6;
}
BENCHMARK(BM_FillRate)->Args({352, 128})->Args({1600, 900})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SceneUpdate(benchmark::State& state) {
  WorldState s = testing::TestState();
  for (int i = 0; i < 40; ++i) {
    s.agents.push_back(testing::Agent("extra_" + std::to_string(i), Occ3dClass::kCar, -60.0 + 3.0 * i, (i % 2) ? 1.8 : -1.8, 0, 4.4, 1.8, 1.5));
  }
  std::sort(s.agents.begin(), s.agents.end(), [](const AgentState& a, const AgentState& b) { return a.id < b.id; });
  RenderScene& scene = F().scene;
  int step = 0;
  for (auto _ : state) {
    for (auto& a : s.agents) a.box_W.center.x() += 0.1;  // everyone moves
    benchmark::DoNotOptimize(scene.Update(s));
    ++step;
  }
  scene.Update(testing::TestState());
  state.counters["agents"] = static_cast<double>(s.agents.size());
}
BENCHMARK(BM_SceneUpdate)->Unit(benchmark::kMicrosecond);

void BM_Voxelise(benchmark::State& state) {
  const Voxeliser v;
  for (auto _ : state) benchmark::DoNotOptimize(v.Voxelise(F().scene));
}
BENCHMARK(BM_Voxelise)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VoxeliseWithBothMasks(benchmark::State& state) {
  const Voxeliser v;
  const CameraRig rig = NuScenesRig();
  Occ3dLabels labels;
  for (auto _ : state) v.Compute(F().scene, rig, &labels);
}
BENCHMARK(BM_VoxeliseWithBothMasks)->Unit(benchmark::kMillisecond)->UseRealTime();

// One thread, as the closed loop's workers. Arg 1: both masks (what `gen`
// exports); arg 0: semantics and mask_camera, what the loop computes per decision.
void BM_VoxeliseOneThread(benchmark::State& state) {
  VoxeliserConfig c;
  c.threads = 1;
  const Voxeliser v(c);
  const CameraRig rig = NuScenesRig();
  Occ3dLabels labels;
  const bool lidar = state.range(0) != 0;
  for (auto _ : state) {
    if (lidar) v.Compute(F().scene, rig, &labels);
    else v.ComputeWithCameraMask(F().scene, rig, &labels);
  }
}
BENCHMARK(BM_VoxeliseOneThread)->ArgName("lidar_mask")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// mask_camera on the ground truth of real drives: the first 24 labels.npz of
// an export (`occloop gen`), read from $OCCLOOP_BENCH_EXPORT (skipped when
// unset), one thread, at the loop's camera resolution (352 x 128). The test
// street above has few solids; exported scenes are what the loop voxelises.
void BM_CameraMaskOnExport(benchmark::State& state) {
  const char* root = std::getenv("OCCLOOP_BENCH_EXPORT");
  if (root == nullptr) {
    state.SkipWithError("set OCCLOOP_BENCH_EXPORT to an export's dataroot (occloop gen --out DIR)");
    return;
  }
  std::vector<std::string> files;
  const std::string gts = std::string(root) + "/gts";
  if (std::filesystem::is_directory(gts)) {
    for (const auto& e : std::filesystem::recursive_directory_iterator(gts)) {
      if (e.path().filename() == "labels.npz") files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  if (files.size() > 24) files.resize(24);
  if (files.empty()) {
    state.SkipWithError("no gts/*/*/labels.npz under $OCCLOOP_BENCH_EXPORT");
    return;
  }
  std::vector<OccupancyGrid> grids;
  for (const std::string& f : files) {
    OccupancyGrid g;
    g.spec = Occ3dGrid();
    const NpzFile npz = NpzFile::Open(f);
    g.labels = npz.Require("semantics", NpyDtype::kUint8, {200, 200, 16}).bytes;
    grids.push_back(std::move(g));
  }
  VoxeliserConfig c;
  c.threads = 1;
  const Voxeliser v(c);
  const CameraRig rig = NuScenesRig().Scaled(352, 128);
  // The first mask for a rig traces its ray paths (once per process); timed apart.
  static double first_call_ms = -1;
  if (first_call_ms < 0) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(v.CameraMask(grids[0], rig));
    first_call_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  size_t n = 0;
  for (auto _ : state) benchmark::DoNotOptimize(v.CameraMask(grids[n++ % grids.size()], rig));
  state.counters["grids"] = static_cast<double>(grids.size());
  state.counters["first_call_ms"] = first_call_ms;
}
BENCHMARK(BM_CameraMaskOnExport)->Unit(benchmark::kMillisecond)->UseRealTime();

// The closed-loop budget: six views at model resolution plus GT with masks.
void BM_ModelFrame(benchmark::State& state) {
  const Voxeliser v;
  const CameraRig rig = NuScenesRig().Scaled(352, 128);
  std::vector<CameraImages> views;
  Occ3dLabels labels;
  for (auto _ : state) {
    R().Render(F().scene, rig, &views);
    v.Compute(F().scene, NuScenesRig(), &labels);
  }
}
BENCHMARK(BM_ModelFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace occloop

BENCHMARK_MAIN();
