// sim_suite_check SUITE.yaml [CACHE_DIR]: the expert (SUMO drives the ego)
// over every scenario of a suite, one after another in this process. Prints
// one line per run and exits non-zero when a run fails, has SUMO warnings,
// or never has traffic within 50 m of the ego.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "core/error.h"
#include "core/log.h"
#include "scenarios/scenario.h"
#include "sim/traffic_sim.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SUITE.yaml [CACHE_DIR]\n", argv[0]);
    return 2;
  }
  const std::string cache = argc > 2 ? argv[2] : ".cache/scenarios";
  int failures = 0;
  try {
    const occloop::Suite suite = occloop::LoadSuite(argv[1]);
    std::printf("%-34s %6s %7s %8s %8s %8s %6s %s\n", "run", "dur_s", "sim_s", "wall_s", "agents", "near50", "arrive", "warnings");
    for (const auto& e : suite.entries) {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        const occloop::ScenarioSpec spec = occloop::LoadScenario(e.scenario_file);
        const occloop::SimSetup setup = occloop::MaterialiseScenario(spec, e.seed, cache);
        const auto t1 = std::chrono::steady_clock::now();
        auto sim = occloop::TrafficSim::Start(setup);
        double agents = 0, near = 0;
        long n = 0;
        int near_steps = 0;
        while (!sim->Finished()) {
          const occloop::WorldState& w = sim->Step();
          agents += w.agents.size();
          int k = 0;
          for (const auto& a : w.agents) {
            if ((a.box_W.center.head<2>() - w.ego.box_W.center.head<2>()).norm() < 50.0) ++k;
          }
          near += k;
          near_steps += k > 0;
          ++n;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double gen = std::chrono::duration<double>(t1 - t0).count();
        const auto& warns = sim->sim_warnings();
        std::printf("%-34s %6.1f %7.1f %8.2f %8.1f %8.1f %6s %zu (materialise %.2f s)\n", e.run_id().c_str(),
                    setup.duration_s, sim->state().t_s, wall, n ? agents / n : 0.0, n ? near / n : 0.0,
                    sim->state().ego_arrived ? "yes" : "no", warns.size(), gen);
        for (const auto& w : warns) std::printf("    warning: %s\n", w.c_str());
        if (!warns.empty() || near_steps == 0) ++failures;
      } catch (const std::exception& ex) {
        std::printf("%-34s FAILED: %s\n", e.run_id().c_str(), ex.what());
        ++failures;
      }
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "%s\n", ex.what());
    return 2;
  }
  return failures == 0 ? 0 : 1;
}
