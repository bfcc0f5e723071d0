// sim_suite_check SUITE.yaml [CACHE_DIR] [--seeds 0,1,2]: the expert (SUMO
// drives the ego) over every scenario of a suite, one after another in this
// process. Prints one line per run: agents within 100 m and 30 m of the ego
// (average and maximum over the steps), the Occ3D classes seen within 100 m,
// the expert's route completion (share of the route from its start point
// driven by the end, 1 when it arrived), its hardest braking, its largest
// distance from the route centreline (rear axle), and SUMO's warnings. --seeds replaces the suite's seeds for every scenario. Exits 1
// when a run fails, has SUMO warnings, or never has traffic within 30 m.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <set>
#include <sstream>
#include <string>

#include "core/error.h"
#include "core/log.h"
#include "scenarios/scenario.h"
#include "sim/traffic_sim.h"

namespace {

std::string ShortClass(occloop::Occ3dClass c) {
  switch (c) {
    case occloop::Occ3dClass::kCar: return "car";
    case occloop::Occ3dClass::kTruck: return "truck";
    case occloop::Occ3dClass::kTrailer: return "trailer";
    case occloop::Occ3dClass::kBus: return "bus";
    case occloop::Occ3dClass::kMotorcycle: return "moto";
    case occloop::Occ3dClass::kBicycle: return "bike";
    case occloop::Occ3dClass::kPedestrian: return "ped";
    case occloop::Occ3dClass::kConstructionVehicle: return "constr";
    default: return std::string(occloop::Occ3dClassName(c));
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string suite_file, cache = ".cache/scenarios";
  std::vector<uint64_t> seeds;
  std::string trace;  // run id to trace step by step
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ',')) seeds.push_back(std::stoull(tok));
    } else if (std::strcmp(argv[i], "--trace") == 0 && i + 1 < argc) {
      trace = argv[++i];
    } else if (positional == 0) {
      suite_file = argv[i], ++positional;
    } else {
      cache = argv[i], ++positional;
    }
  }
  if (suite_file.empty()) {
    std::fprintf(stderr, "usage: %s SUITE.yaml [CACHE_DIR] [--seeds 0,1,2]\n", argv[0]);
    return 2;
  }
  int failures = 0;
  try {
    occloop::Suite suite = occloop::LoadSuite(suite_file);
    if (!seeds.empty()) {
      std::vector<occloop::SuiteEntry> entries;
      std::set<std::string> done;
      for (const auto& e : suite.entries) {
        if (!done.insert(e.scenario_file).second) continue;
        for (uint64_t s : seeds) {
          occloop::SuiteEntry x = e;
          x.seed = s;
          entries.push_back(x);
        }
      }
      suite.entries = entries;
    }
    std::printf("%-34s %5s %6s %5s %4s %5s %4s %6s %6s %5s %5s %-30s %s\n", "run", "dur_s", "wall_s", "avg100", "max",
                "avg30", "max", "route", "arrive", "minacc", "latmx", "classes_100m", "warnings");
    for (const auto& e : suite.entries) {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        const occloop::ScenarioSpec spec = occloop::LoadScenario(e.scenario_file);
        const occloop::SimSetup setup = occloop::MaterialiseScenario(spec, e.seed, cache);
        auto sim = occloop::TrafficSim::Start(setup);
        const occloop::Polyline2& route = sim->static_map().route_W();
        const double s_first = route.Project(sim->state().ego.X_WE.translation()).s_m;
        double s = s_first;
        double sum100 = 0, sum30 = 0, min_accel = 0, max_lateral = 0;
        int max100 = 0, max30 = 0, steps30 = 0;
        long n = 0;
        std::set<std::string> classes;
        while (!sim->Finished()) {
          const occloop::WorldState& w = sim->Step();
          if (!w.ego_arrived) {
            const occloop::Polyline2::Projection pr = route.Project(w.ego.X_WE.translation(), s);
            s = pr.s_m;
            max_lateral = std::max(max_lateral, std::abs(pr.lateral_m));
            min_accel = std::min(min_accel, w.ego.accel_mps2);
          }
          if (e.run_id() == trace && w.step % 5 == 0) {
            // Ego and its nearest agents, in the ego frame (x ahead, y left).
            std::printf("  t=%5.1f lane=%-10s s=%6.1f v=%5.2f a=%5.2f", w.t_s, w.ego_lane_id.c_str(), s, w.ego.speed_mps,
                        w.ego.accel_mps2);
            const occloop::Pose2 X_EW = w.ego.X_WE.Inverse();
            std::vector<std::pair<double, std::string>> near;
            for (const auto& a : w.agents) {
              const occloop::Vec2 p = X_EW * occloop::Vec2(a.box_W.center.head<2>());
              if (p.norm() < 30.0) {
                char buf[96];
                std::snprintf(buf, sizeof(buf), " %s(%.1f,%.1f v%.1f)", a.id.c_str(), p.x(), p.y(), a.speed_mps);
                near.emplace_back(p.norm(), buf);
              }
            }
            std::sort(near.begin(), near.end());
            for (size_t i = 0; i < near.size() && i < 5; ++i) std::printf("%s", near[i].second.c_str());
            std::printf("\n");
          }
          int k100 = 0, k30 = 0;
          for (const auto& a : w.agents) {
            const double d = (a.box_W.center.head<2>() - w.ego.box_W.center.head<2>()).norm();
            if (a.id.find("/trailer") != std::string::npos) {
              classes.insert(ShortClass(a.cls));
              continue;  // counted with its truck
            }
            if (d < 100.0) ++k100, classes.insert(ShortClass(a.cls));
            if (d < 30.0) ++k30;
          }
          sum100 += k100;
          sum30 += k30;
          max100 = std::max(max100, k100);
          max30 = std::max(max30, k30);
          steps30 += k30 > 0;
          ++n;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double remaining = route.length_m() - s_first;
        const bool arrived = sim->state().ego_arrived;
        const double completion = arrived ? 1.0 : (remaining > 1e-9 ? std::clamp((s - s_first) / remaining, 0.0, 1.0) : 1.0);
        std::string cls;
        for (const auto& c : classes) cls += (cls.empty() ? "" : ",") + c;
        const auto& warns = sim->sim_warnings();
        std::printf("%-34s %5.1f %6.2f %5.1f %4d %5.1f %4d %6.2f %6s %5.1f %5.2f %-30s %zu\n", e.run_id().c_str(),
                    setup.duration_s, wall, n ? sum100 / n : 0.0, max100, n ? sum30 / n : 0.0, max30, completion,
                    arrived ? "yes" : "no", min_accel, max_lateral, cls.c_str(), warns.size());
        for (const auto& w : warns) std::printf("    warning: %s\n", w.c_str());
        if (!warns.empty() || steps30 == 0) ++failures;
      } catch (const std::exception& ex) {
        std::printf("%-34s FAILED: %s\n", e.run_id().c_str(), ex.what());
        ++failures;
      }
      std::fflush(stdout);
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "%s\n", ex.what());
    return 2;
  }
  return failures == 0 ? 0 : 1;
}
