// `occloop render SCENARIO --at 5.0 --out sheet.png [--seed S]
//  [--resolution 1600x900] [--cache DIR]`: drives the scenario's expert (SUMO
// drives the ego) to time t, renders the six cameras and the ground-truth
// occupancy, and writes a contact sheet.
#include <chrono>
#include <filesystem>
#include <iostream>

#include "apps/command_registry.h"
#include "core/camera_rig.h"
#include "core/error.h"
#include "core/image_size.h"
#include "core/log.h"
#include "render/contact_sheet.h"
#include "render/rasteriser.h"
#include "render/scene.h"
#include "render/voxeliser.h"
#include "scenarios/scenario.h"
#include "sim/traffic_sim.h"

namespace occloop::apps {
namespace {

const CommandRegistrar kRegistrar("render", [](CLI::App& app, int* exit_code) {
  struct Args {
    std::string scenario_file, out, cache, resolution = "800x450";
    double at_s = 5.0;
    uint64_t seed = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("render", "Render the six cameras and GT occupancy of a scenario at time t");
  cmd->add_option("scenario", args->scenario_file, "Scenario YAML")->required();
  cmd->add_option("--at", args->at_s, "Episode time (s) at which to render")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", args->out, "Contact sheet PNG")->required();
  CLI::Option* seed_opt = cmd->add_option("--seed", args->seed, "Seed (default: the scenario's)");
  cmd->add_option("--resolution", args->resolution, "Camera resolution WxH")->capture_default_str();
  cmd->add_option("--cache", args->cache, "Generated networks (default: the folder of OUT/.cache)");
  cmd->callback([&app, args, seed_opt, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    int width = 0, height = 0;
    try {
      ParseResolution(args->resolution, &width, &height);
    } catch (const std::invalid_argument& e) {
      std::cerr << "occloop: --resolution: " << e.what() << "\n";
      *exit_code = 2;
      return;
    }
    const ScenarioSpec spec = LoadScenario(args->scenario_file);
    const uint64_t seed = seed_opt->count() ? args->seed : spec.seed;
    const std::filesystem::path out_path(args->out);
    const std::string cache = args->cache.empty()
                                  ? (out_path.has_parent_path() ? out_path.parent_path() : std::filesystem::path(".")).string() + "/.cache"
                                  : args->cache;
    SimSetup setup = MaterialiseScenario(spec, seed, cache);
    setup.expert_drives_ego = true;
    const auto t0 = std::chrono::steady_clock::now();
    std::unique_ptr<TrafficSim> sim = TrafficSim::Start(setup);
    while (sim->state().t_s + 1e-9 < args->at_s && !sim->Finished()) sim->Step();
    const WorldState& state = sim->state();
    if (state.t_s + 1e-9 < args->at_s) {
      Log().warn("{}: the episode ended at t = {:.1f} s, before --at {:.1f} s; rendering its last step", spec.file,
                 state.t_s, args->at_s);
    }
    SceneConfig scene_config;
    scene_config.seed = seed;
    RenderScene scene(sim->static_map(), scene_config);
    scene.Update(state);
    Rasteriser raster;
    const auto views = raster.Render(scene, NuScenesRig().Scaled(width, height));
    const Occ3dLabels labels = Voxeliser().Compute(scene, NuScenesRig());
    WritePng(args->out, ContactSheet(views, labels.semantics, &labels.mask_camera));
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << args->out << ": " << spec.name << " seed " << seed << " at t = " << state.t_s << " s, "
              << state.agents.size() << " agents, " << views.size() << " views at " << width << "x" << height << " ("
              << wall_s << " s)\n";
    *exit_code = 0;
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
