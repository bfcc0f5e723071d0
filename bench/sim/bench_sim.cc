// SUMO steps per second through TrafficSim (expert ego, WorldState built
// every step) with 0, 50 and 200 surrounding vehicles on a 3 x 3 grid.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "sim/traffic_sim.h"

namespace {

const std::string kDir = OCCLOOP_BENCH_DATA_DIR;

std::string Net() {
  const std::string net = kDir + "/grid.net.xml";
  if (!std::filesystem::exists(net)) {
    std::filesystem::create_directories(kDir);
    const std::string cmd = "SUMO_HOME=/usr/share/sumo netgenerate --grid --grid.number 4 --grid.length 150 "
                            "-L 2 --no-turnarounds true --seed 0 -o " + net + " > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) std::abort();
  }
  return net;
}

// n vehicles inserted at t = 0 on 12 loop-free routes that stay in the grid.
std::string Routes(int n) {
  const std::string f = kDir + "/bench_" + std::to_string(n) + ".rou.xml";
  std::ofstream out(f);
  out << "<routes>\n";
  const char* routes[] = {"A0B0 B0C0 C0D0", "D0C0 C0B0 B0A0", "A1B1 B1C1 C1D1", "D1C1 C1B1 B1A1",
                          "A2B2 B2C2 C2D2", "D2C2 C2B2 B2A2", "A0A1 A1A2 A2A3", "A3A2 A2A1 A1A0",
                          "B0B1 B1B2 B2B3", "B3B2 B2B1 B1B0", "C0C1 C1C2 C2C3", "C3C2 C2C1 C1C0"};
  for (int i = 0; i < n; ++i) {
    out << "  <vehicle id=\"v" << i << "\" depart=\"0\" departPos=\"random_free\" departLane=\"random\">\n"
        << "    <route edges=\"" << routes[i % 12] << "\"/>\n  </vehicle>\n";
  }
  out << "</routes>\n";
  return f;
}

void BM_SumoStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  occloop::SimSetup s;
  s.scenario_file = "bench_sim";
  s.net_file = Net();
  s.route_files = {Routes(n)};
  s.duration_s = 1e6;
  s.ego.route_edges = {"A1B1", "B1C1", "C1D1"};
  s.ego.depart_lane = "0";
  s.agent_radius_m = 1000.0;  // every vehicle goes through the WorldState
  auto sim = occloop::TrafficSim::Start(s);
  for (int i = 0; i < 10; ++i) sim->Step();  // inserted
  long steps = 0;
  for (auto _ : state) {
    if (sim->Finished()) {
      state.SkipWithError("ego arrived");
      break;
    }
    benchmark::DoNotOptimize(sim->Step().agents.size());
    ++steps;
  }
  state.counters["agents"] = static_cast<double>(sim->state().agents.size());
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SumoStep)->Arg(0)->Arg(50)->Arg(200)->Iterations(250)->Repetitions(5)->ReportAggregatesOnly(true)
    ->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
