// bench_planner: the safety gate and the OMPL fallback.
//   BM_HeightMapBuild      one 200x200x16 grid -> HeightMap
//   BM_GateCheck           one 6-waypoint trajectory through 4 grids + agents + drivable + kinematics
//   BM_GatePrepare         Prepare (4 height maps) per decision
//   BM_FallbackBlockedLane planning time distribution over 200 seeds (median_ms, p95_ms counters)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "planner/fallback_planner.h"
#include "planner/safety_gate.h"
#include "fixtures/planner_scenes.h"

namespace occloop {
namespace {

/// A street-like grid: ground everywhere, building walls at |y| > 12 m,
/// parked cars along the kerb at y = -3.5 m every 8 m, a tree canopy.
OccupancyGrid StreetGrid(const Pose2& X_WE, double t_s) {
  OccupancyGrid g = OccupancyGrid::Free(X_WE, t_s);
  const OccGridSpec& s = g.spec;
  for (int i = 0; i < s.nx; ++i) {
    for (int j = 0; j < s.ny; ++j) {
      double x, y, z;
      s.VoxelCenter(i, j, 0, &x, &y, &z);
      for (int k = 0; k <= 2; ++k) g.labels[s.Index(i, j, k)] = static_cast<uint8_t>(Occ3dClass::kDriveableSurface);
      if (std::abs(y) > 12.0) {
        for (int k = 3; k < s.nz; ++k) g.labels[s.Index(i, j, k)] = static_cast<uint8_t>(Occ3dClass::kManmade);
      } else if (y > -4.5 && y < -2.5 && std::fmod(x + 40.0, 8.0) < 4.5) {
        for (int k = 3; k <= 6; ++k) g.labels[s.Index(i, j, k)] = static_cast<uint8_t>(Occ3dClass::kCar);
      } else if (y > 6.0 && y < 9.0) {
        for (int k = 9; k <= 13; ++k) g.labels[s.Index(i, j, k)] = static_cast<uint8_t>(Occ3dClass::kVegetation);
      }
    }
  }
  return g;
}

void BM_HeightMapBuild(benchmark::State& state) {
  const OccupancyGrid g = StreetGrid(Pose2(), 0.0);
  for (auto _ : state) {
    HeightMap hm = HeightMap::Build(g, 0.0, kEgoHeight_m);
    benchmark::DoNotOptimize(hm);
  }
}
BENCHMARK(BM_HeightMapBuild)->Unit(benchmark::kMicrosecond);

struct GateScene {
  StaticMap map = testing::StraightRoad(3);
  Perceived perceived;
  EgoState ego = testing::EgoAt(Pose2(0, 0, 0), 10.0);
  GateScene() {
    OccupancyForecast f;
    for (int k = 0; k <= 3; ++k) f.grids.push_back(StreetGrid(ego.X_WE, k));
    perceived.occupancy = std::move(f);
    for (int a = 0; a < 20; ++a) {
      perceived.agents.push_back(testing::Agent("v" + std::to_string(a),
                                                testing::GroundBox(-30.0 + 6.0 * a, 3.2 * (a % 3 == 0 ? 1 : 2), 0, 4.5, 1.9),
                                                Vec2(8.0, 0.0)));
    }
  }
  PlannerInput input() const { return testing::Input(ego, &perceived, &map); }
};

void BM_GateCheck(benchmark::State& state) {
  GateScene scene;
  SafetyGate gate;
  gate.Prepare(scene.input());
  const Trajectory t = ConstantVelocityTrajectory(10.0);
  if (!gate.Check(t).accepted) state.SkipWithError("benchmark trajectory should be accepted (full check)");
  for (auto _ : state) {
    GateResult r = gate.Check(t);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_GateCheck)->Unit(benchmark::kMicrosecond);

void BM_GatePrepare(benchmark::State& state) {
  GateScene scene;
  SafetyGate gate;
  const PlannerInput in = scene.input();
  for (auto _ : state) gate.Prepare(in);
}
BENCHMARK(BM_GatePrepare)->Unit(benchmark::kMillisecond);

void BM_FallbackBlockedLane(benchmark::State& state) {
  const StaticMap map =
      testing::StraightRoad(2, {{"digger", Occ3dClass::kConstructionVehicle, testing::GroundBox(25, 0, 0, 6.0, 2.6, 3.0)}});
  const Perceived perceived;
  const PlannerInput in = testing::Input(testing::EgoAt(Pose2(0, 0, 0), 8.0), &perceived, &map);
  SafetyGate gate;
  gate.Prepare(in);
  std::vector<double> times;
  int solved = 0;
  uint32_t seed = 0;
  for (auto _ : state) {
    FallbackConfig c;
    c.seed = ++seed;
    const FallbackResult r = FallbackPlanner(c).Plan(gate, in);
    times.push_back(r.planning_time_ms);
    solved += r.status == FallbackStatus::kExactSolution;
  }
  std::sort(times.begin(), times.end());
  state.counters["median_ms"] = times[times.size() / 2];
  state.counters["p95_ms"] = times[std::min(times.size() - 1, static_cast<size_t>(0.95 * times.size()))];
  state.counters["solved_frac"] = static_cast<double>(solved) / times.size();
}
BENCHMARK(BM_FallbackBlockedLane)->Iterations(200)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace occloop

BENCHMARK_MAIN();
