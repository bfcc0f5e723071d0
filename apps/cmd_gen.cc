// `occloop gen SUITE --out DIR [--resolution 1600x900] [-j N] [--max-duration S]
//  [--cache DIR]`: runs every entry of the suite with the expert (SUMO drives
// the ego) and exports a nuScenes-layout dataset at the 2 Hz keyframes:
//
//   DIR/v1.0-<suite>/*.json                nuScenes tables (one scene per run)
//   DIR/samples/CAM_*/<scene>__CAM_*__<us>.jpg
//   DIR/depth/CAM_*/<same stem>.png        uint16 millimetres, 0 = no surface
//   DIR/semantic/CAM_*/<same stem>.png     uint8 Occ3D class ids, 17 = sky
//   DIR/gts/<scene>/<sample_token>/labels.npz   Occ3D semantics + masks
//   DIR/maps/<token>.png                   the devkit's map mask (datasets/map_mask.h)
//
// The export's global frame is SUMO's world frame shifted by
// kExportGlobalOffset_m (100 m) in x and y (datasets/map_mask.h: the devkit's
// map mask cannot hold negative coordinates, and a SUMO network's lanes reach
// below 0 by up to half a road width). Annotations are the agents and props of
// the world state (global frame, size w, l, h). No point cloud is exported, so sample_annotation.num_lidar_pts
// holds the number of the instance's voxels the simulated lidar observed
// (mask_lidar), and visibility_token bins the share of its voxels in
// mask_camera (1: 0-40 %, 2: 40-60 %, 3: 60-80 %, 4: 80-100 %).
//
// Scenes run in N forked worker processes (libsumo allows one simulation per
// process). Each finished scene leaves its tables under DIR/.parts/<scene>/
// with a `done` marker, so a killed run resumes where it stopped; the tables
// are merged in suite order at the end, so the bytes do not depend on -j.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "apps/command_registry.h"
#include "core/camera_rig.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "core/time_base.h"
#include "datasets/map_mask.h"
#include "datasets/nuscenes.h"
#include "render/rasteriser.h"
#include "render/scene.h"
#include "render/voxeliser.h"
#include "scenarios/scenario.h"
#include "sim/traffic_sim.h"

namespace occloop::apps {
namespace {

constexpr int64_t kEpochUs = 1600000000000000;  // scene i starts at kEpochUs + i * 10^9 us

struct GenArgs {
  std::string suite_file, out, cache, resolution = "1600x900";
  int jobs = 1;
  double max_duration_s = 0.0;
};

const char* CategoryName(Occ3dClass c) {
  switch (c) {
    case Occ3dClass::kCar: return "vehicle.car";
    case Occ3dClass::kTruck: return "vehicle.truck";
    case Occ3dClass::kBus: return "vehicle.bus.rigid";
    case Occ3dClass::kTrailer: return "vehicle.trailer";
    case Occ3dClass::kConstructionVehicle: return "vehicle.construction";
    case Occ3dClass::kMotorcycle: return "vehicle.motorcycle";
    case Occ3dClass::kBicycle: return "vehicle.bicycle";
    case Occ3dClass::kPedestrian: return "human.pedestrian.adult";
    case Occ3dClass::kBarrier: return "movable_object.barrier";
    case Occ3dClass::kTrafficCone: return "movable_object.trafficcone";
    default: return "movable_object.debris";
  }
}

const std::vector<std::string>& AttributeNames() {
  static const std::vector<std::string> kNames = {"vehicle.moving", "vehicle.stopped", "vehicle.parked",
                                                  "pedestrian.moving", "pedestrian.standing", "cycle.with_rider"};
  return kNames;
}

std::string Tok(const std::string& key) { return NuToken(0, key); }

// Shared rows every part carries (so each part reads back on its own).
void AddFixedRows(NuScenesTables* t) {
  std::set<std::string> cats;
  for (int c = 0; c < kNumOccupiedClasses; ++c) cats.insert(CategoryName(static_cast<Occ3dClass>(c)));
  for (const std::string& c : cats) t->category.push_back({Tok("category:" + c), c, "occloop simulated " + c});
  for (const std::string& a : AttributeNames()) t->attribute.push_back({Tok("attribute:" + a), a, a});
  t->visibility = {{"1", "v0-40", "0-40% of the instance's voxels seen by a camera"},
                   {"2", "v40-60", "40-60%"}, {"3", "v60-80", "60-80%"}, {"4", "v80-100", "80-100%"}};
  for (const CameraSpec& c : NuScenesRig().cameras) t->sensor.push_back({Tok("sensor:" + c.name), c.name, "camera"});
}

// Share of an agent's voxels that are observed, and the lidar-observed count.
void BoxVisibility(const Occ3dLabels& labels, const Box& box_E, int* visible_pct, int* lidar_voxels) {
  const OccGridSpec& g = labels.semantics.spec;
  int total = 0, seen = 0, lidar = 0;
  const double r = 0.5 * std::hypot(box_E.length, box_E.width);
  const Pose2 X_EB = box_E.pose2(), X_BE = X_EB.Inverse();
  for (double x = box_E.center.x() - r; x <= box_E.center.x() + r; x += g.voxel_size_m) {
    for (double y = box_E.center.y() - r; y <= box_E.center.y() + r; y += g.voxel_size_m) {
      for (double z = box_E.center.z() - 0.5 * box_E.height; z <= box_E.center.z() + 0.5 * box_E.height; z += g.voxel_size_m) {
        int i, j, k;
        if (!g.VoxelOf(x, y, z, &i, &j, &k)) continue;
        double cx, cy, cz;
        g.VoxelCenter(i, j, k, &cx, &cy, &cz);
        const Vec2 p_B = X_BE * Vec2(cx, cy);
        if (std::abs(p_B.x()) > 0.5 * box_E.length + 0.2 || std::abs(p_B.y()) > 0.5 * box_E.width + 0.2) continue;
        const size_t idx = g.Index(i, j, k);
        if (labels.semantics.labels[idx] == kFreeLabel) continue;
        ++total;
        seen += labels.mask_camera[idx];
        lidar += labels.mask_lidar[idx];
      }
    }
  }
  *visible_pct = total ? 100 * seen / total : 0;
  *lidar_voxels = lidar;
}

std::array<double, 4> YawQuaternion(double yaw) { return QuaternionWxyz(RotZ(yaw)); }

// Runs one suite entry and writes its images, labels and part tables.
void GenerateScene(const GenArgs& args, const SuiteEntry& entry, size_t entry_index, int width, int height) {
  const std::string scene_name = entry.run_id();
  const std::string part_dir = args.out + "/.parts/" + scene_name;
  const ScenarioSpec spec = LoadScenario(entry.scenario_file);
  SimSetup setup = MaterialiseScenario(spec, entry.seed, args.cache);
  setup.expert_drives_ego = true;
  if (args.max_duration_s > 0) setup.duration_s = std::min(setup.duration_s, args.max_duration_s);
  std::unique_ptr<TrafficSim> sim = TrafficSim::Start(setup);
  SceneConfig scene_config;
  scene_config.seed = entry.seed;
  RenderScene scene(sim->static_map(), scene_config);
  Rasteriser raster;
  const Voxeliser voxeliser;
  const CameraRig rig = NuScenesRig().Scaled(width, height);

  NuScenesTables t;
  AddFixedRows(&t);
  const std::string log_token = Tok(scene_name + ":log");
  t.log.push_back({log_token, scene_name, "occloop-sim", "2020-09-13", spec.name});
  // The devkit's map mask of the drivable area, one file per distinct network.
  const std::string mask_png = EncodeMapMaskPng(DrivableAreaMask(sim->static_map(), kExportGlobalOffset_m, spec.file));
  const std::string map_token = Tok("map:" + mask_png);
  const std::string map_file = "maps/" + map_token + ".png";
  if (!FileExists(args.out + "/" + map_file)) WriteFileAtomic(args.out + "/" + map_file, mask_png);
  t.map.push_back({map_token, "semantic_prior", map_file, {log_token}});
  for (const CameraSpec& c : rig.cameras) {
    NuCalibratedSensor cs;
    cs.token = Tok(scene_name + ":calibrated_sensor:" + c.name);
    cs.sensor_token = Tok("sensor:" + c.name);
    cs.translation = {c.X_EC.translation().x(), c.X_EC.translation().y(), c.X_EC.translation().z()};
    cs.rotation = QuaternionWxyz(c.X_EC.linear());
    const Eigen::Matrix3d K = c.intrinsics.K();
    for (int r = 0; r < 3; ++r) cs.camera_intrinsic.push_back({K(r, 0), K(r, 1), K(r, 2)});
    t.calibrated_sensor.push_back(cs);
  }
  const std::string scene_token = Tok(scene_name + ":scene");
  std::map<std::string, size_t> last_data_row;        // channel -> sample_data row
  std::map<std::string, size_t> last_ann_row;         // instance token -> sample_annotation row
  std::map<std::string, size_t> instance_row;         // instance token -> instance row
  std::vector<CameraImages> views;  // reused: no page faults per keyframe
  Occ3dLabels labels;
  const int64_t base_us = kEpochUs + static_cast<int64_t>(entry_index) * 1000000000;
  long keyframe = 0;
  while (true) {
    const WorldState& state = sim->state();
    if (state.step % kStepsPerKeyframe == 0) {
      scene.Update(state);
      const int64_t ts = base_us + static_cast<int64_t>(std::llround(state.t_s * 1e6));
      const std::string sample_token = Tok(scene_name + ":sample:" + std::to_string(keyframe));
      NuSample smp{sample_token, scene_token, "", "", ts};
      if (!t.sample.empty()) {
        smp.prev = t.sample.back().token;
        t.sample.back().next = sample_token;
      }
      t.sample.push_back(smp);
      raster.Render(scene, rig, &views);
      voxeliser.Compute(scene, NuScenesRig(), &labels);
      for (const CameraImages& im : views) {
        const std::string stem = scene_name + "__" + im.camera_name + "__" + std::to_string(ts);
        const std::string jpg = "samples/" + im.camera_name + "/" + stem + ".jpg";
        WriteRgbImage(args.out + "/" + jpg, im);
        WriteDepthPngMm(args.out + "/depth/" + im.camera_name + "/" + stem + ".png", im);
        WriteSemanticPng(args.out + "/semantic/" + im.camera_name + "/" + stem + ".png", im);
        NuEgoPose ep;
        ep.token = Tok(scene_name + ":ego_pose:" + std::to_string(keyframe) + ":" + im.camera_name);
        ep.timestamp = ts;
        ep.translation = {state.ego.X_WE.x + kExportGlobalOffset_m, state.ego.X_WE.y + kExportGlobalOffset_m, 0.0};
        ep.rotation = YawQuaternion(state.ego.X_WE.yaw);
        t.ego_pose.push_back(ep);
        NuSampleData d;
        d.token = Tok(scene_name + ":sample_data:" + std::to_string(keyframe) + ":" + im.camera_name);
        d.sample_token = sample_token;
        d.ego_pose_token = ep.token;
        d.calibrated_sensor_token = Tok(scene_name + ":calibrated_sensor:" + im.camera_name);
        d.filename = jpg;
        d.fileformat = "jpg";
        d.timestamp = ts;
        d.is_key_frame = true;
        d.width = im.width;
        d.height = im.height;
        auto it = last_data_row.find(im.camera_name);
        if (it != last_data_row.end()) {
          d.prev = t.sample_data[it->second].token;
          t.sample_data[it->second].next = d.token;
        }
        last_data_row[im.camera_name] = t.sample_data.size();
        t.sample_data.push_back(d);
      }
      Occ3dLabelArrays arrays{labels.semantics.labels, labels.mask_lidar, labels.mask_camera};
      WriteOcc3dLabels(args.out + "/gts/" + scene_name + "/" + sample_token + "/labels.npz", arrays);
      // Annotations: agents and props, boxes in the global frame.
      struct Annotated { std::string id; Occ3dClass cls; Box box_W; double speed_mps; bool parked; };
      std::vector<Annotated> objects;
      for (const AgentState& a : state.agents) objects.push_back({a.id, a.cls, a.box_W, a.speed_mps, false});
      for (const StaticObstacle& p : sim->static_map().props()) objects.push_back({"prop:" + p.id, p.cls, p.box_W, 0.0, true});
      const Pose2 X_EW = state.ego.X_WE.Inverse();
      for (const Annotated& o : objects) {
        const std::string inst_token = Tok(scene_name + ":instance:" + o.id);
        NuSampleAnnotation a;
        a.token = Tok(scene_name + ":annotation:" + std::to_string(keyframe) + ":" + o.id);
        a.sample_token = sample_token;
        a.instance_token = inst_token;
        int visible_pct = 0;
        BoxVisibility(labels, o.box_W.TransformedBy(X_EW), &visible_pct, &a.num_lidar_pts);
        a.visibility_token = visible_pct < 40 ? "1" : visible_pct < 60 ? "2" : visible_pct < 80 ? "3" : "4";
        a.translation = {o.box_W.center.x() + kExportGlobalOffset_m, o.box_W.center.y() + kExportGlobalOffset_m,
                         o.box_W.center.z()};
        a.size = {o.box_W.width, o.box_W.length, o.box_W.height};
        a.rotation = YawQuaternion(o.box_W.yaw);
        std::string attribute;
        if (o.cls == Occ3dClass::kPedestrian) attribute = std::abs(o.speed_mps) > 0.2 ? "pedestrian.moving" : "pedestrian.standing";
        else if (o.cls == Occ3dClass::kBicycle || o.cls == Occ3dClass::kMotorcycle) attribute = "cycle.with_rider";
        else if (IsVehicleClass(o.cls)) attribute = o.parked ? "vehicle.parked" : std::abs(o.speed_mps) > 0.2 ? "vehicle.moving" : "vehicle.stopped";
        if (!attribute.empty()) a.attribute_tokens.push_back(Tok("attribute:" + attribute));
        auto prev = last_ann_row.find(inst_token);
        if (prev != last_ann_row.end()) {
          a.prev = t.sample_annotation[prev->second].token;
          t.sample_annotation[prev->second].next = a.token;
        }
        last_ann_row[inst_token] = t.sample_annotation.size();
        auto inst = instance_row.find(inst_token);
        if (inst == instance_row.end()) {
          instance_row[inst_token] = t.instance.size();
          t.instance.push_back({inst_token, Tok(std::string("category:") + CategoryName(o.cls)), a.token, a.token, 1});
        } else {
          NuInstance& in = t.instance[inst->second];
          in.last_annotation_token = a.token;
          ++in.nbr_annotations;
        }
        t.sample_annotation.push_back(a);
      }
      ++keyframe;
    }
    if (sim->Finished()) break;
    sim->Step();
  }
  if (t.sample.empty()) throw std::runtime_error(scene_name + ": the episode produced no keyframe");
  t.scene.push_back({scene_token, log_token, scene_name, spec.description, t.sample.front().token, t.sample.back().token,
                     static_cast<int>(t.sample.size())});
  WriteNuScenes(part_dir, "tables", t);
  WriteFileAtomic(part_dir + "/done", std::to_string(t.sample.size()) + "\n");
}

template <class Row>
void AppendUnique(std::vector<Row>* dst, const std::vector<Row>& src, std::set<std::string>* seen) {
  for (const Row& r : src) if (seen->insert(r.token).second) dst->push_back(r);
}

NuScenesTables MergeParts(const std::string& out, const Suite& suite) {
  NuScenesTables all;
  std::set<std::string> cats, attrs, vis, sensors, maps;
  for (const SuiteEntry& e : suite.entries) {
    const NuScenesTables p = ReadNuScenes(out + "/.parts/" + e.run_id(), "tables");
    all.log.insert(all.log.end(), p.log.begin(), p.log.end());
    all.scene.insert(all.scene.end(), p.scene.begin(), p.scene.end());
    all.sample.insert(all.sample.end(), p.sample.begin(), p.sample.end());
    all.sample_data.insert(all.sample_data.end(), p.sample_data.begin(), p.sample_data.end());
    all.ego_pose.insert(all.ego_pose.end(), p.ego_pose.begin(), p.ego_pose.end());
    all.calibrated_sensor.insert(all.calibrated_sensor.end(), p.calibrated_sensor.begin(), p.calibrated_sensor.end());
    all.instance.insert(all.instance.end(), p.instance.begin(), p.instance.end());
    all.sample_annotation.insert(all.sample_annotation.end(), p.sample_annotation.begin(), p.sample_annotation.end());
    AppendUnique(&all.category, p.category, &cats);
    AppendUnique(&all.attribute, p.attribute, &attrs);
    AppendUnique(&all.visibility, p.visibility, &vis);
    AppendUnique(&all.sensor, p.sensor, &sensors);
    for (const NuMap& m : p.map) {
      if (maps.insert(m.token).second) {
        all.map.push_back(m);
      } else {
        for (NuMap& have : all.map) {
          if (have.token == m.token) have.log_tokens.insert(have.log_tokens.end(), m.log_tokens.begin(), m.log_tokens.end());
        }
      }
    }
  }
  return all;
}

int RunGen(const GenArgs& args) {
  int width = 0, height = 0;
  ParseResolution(args.resolution, &width, &height);
  const Suite suite = LoadSuite(args.suite_file);
  MakeDirs(args.out);
  std::vector<size_t> todo;
  size_t done_before = 0;
  for (size_t i = 0; i < suite.entries.size(); ++i) {
    if (FileExists(args.out + "/.parts/" + suite.entries[i].run_id() + "/done")) ++done_before;
    else todo.push_back(i);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::cerr << "gen " << suite.name << ": " << suite.entries.size() << " scenes (" << done_before << " already done), "
            << width << "x" << height << ", -j " << args.jobs << "\n";
  // Fork the workers before any SUMO or OpenGL state exists in this process.
  const int jobs = std::max(1, std::min<int>(args.jobs, static_cast<int>(todo.size())));
  std::vector<pid_t> pids;
  for (int w = 0; w < jobs && !todo.empty(); ++w) {
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("gen: fork failed");
    if (pid == 0) {
      int rc = 0;
      for (size_t n = w; n < todo.size(); n += jobs) {
        const SuiteEntry& e = suite.entries[todo[n]];
        const auto s0 = std::chrono::steady_clock::now();
        try {
          GenerateScene(args, e, todo[n], width, height);
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
          std::cerr << "  [" << (todo[n] + 1) << "/" << suite.entries.size() << "] " << e.run_id() << ": ok ("
                    << std::stoi(ReadFileToString(args.out + "/.parts/" + e.run_id() + "/done")) << " keyframes, " << s << " s)\n";
        } catch (const std::exception& ex) {
          std::cerr << "  [" << (todo[n] + 1) << "/" << suite.entries.size() << "] " << e.run_id() << ": FAILED: " << ex.what() << "\n";
          rc = 1;
        }
      }
      std::cerr.flush();
      ::_exit(rc);
    }
    pids.push_back(pid);
  }
  int failed_workers = 0;
  for (pid_t pid : pids) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed_workers;
  }
  size_t done = 0;
  for (const SuiteEntry& e : suite.entries) done += FileExists(args.out + "/.parts/" + e.run_id() + "/done");
  if (done != suite.entries.size()) {
    std::cerr << "occloop gen: " << (suite.entries.size() - done) << " of " << suite.entries.size()
              << " scenes failed; rerun the same command to retry them\n";
    return 1;
  }
  const NuScenesTables all = MergeParts(args.out, suite);
  const std::string version = "v1.0-" + suite.name;
  WriteNuScenes(args.out, version, all);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << args.out << "/" << version << ": " << all.scene.size() << " scenes, " << all.sample.size() << " keyframes, "
            << all.sample_annotation.size() << " annotations; " << wall << " s";
  if (!todo.empty() && wall > 0) {
    size_t new_keyframes = 0;
    for (size_t i : todo) for (const NuScene& s : all.scene) if (s.name == suite.entries[i].run_id()) new_keyframes += s.nbr_samples;
    std::cout << " (" << new_keyframes / wall << " keyframes/s)";
  }
  std::cout << "\n";
  return 0;
}

const CommandRegistrar kRegistrar("gen", [](CLI::App& app, int* exit_code) {
  auto args = std::make_shared<GenArgs>();
  CLI::App* cmd = app.add_subcommand("gen", "Export a suite's expert drives as a nuScenes/Occ3D dataset");
  cmd->add_option("suite", args->suite_file, "Suite YAML")->required();
  cmd->add_option("--out", args->out, "Dataset root")->required();
  cmd->add_option("--resolution", args->resolution, "Camera resolution WxH")->capture_default_str();
  cmd->add_option("-j,--jobs", args->jobs, "Worker processes")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-duration", args->max_duration_s, "Cap each episode at this many seconds (0 = the scenario's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--cache", args->cache, "Generated networks (default: OUT/.cache)");
  cmd->callback([&app, args, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    try {
      int w, h;
      ParseResolution(args->resolution, &w, &h);
    } catch (const std::invalid_argument& e) {
      std::cerr << "occloop: --resolution: " << e.what() << "\n";
      *exit_code = 2;
      return;
    }
    if (args->cache.empty()) args->cache = args->out + "/.cache";
    *exit_code = RunGen(*args);
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
