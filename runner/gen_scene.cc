// GenerateScene (runner/gen_export.h): one expert drive, exported keyframe by
// keyframe.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/camera_rig.h"
#include "core/io.h"
#include "core/time_base.h"
#include "datasets/map_mask.h"
#include "datasets/nuscenes.h"
#include "datasets/nuscenes_export.h"
#include "render/rasteriser.h"
#include "render/scene.h"
#include "render/voxeliser.h"
#include "runner/gen_export.h"
#include "sim/traffic_sim.h"

namespace occloop {
namespace {

// World (SUMO) to the export's global frame.
Pose2 GlobalPose(const Pose2& X_WE) { return {X_WE.x + kExportGlobalOffset_m, X_WE.y + kExportGlobalOffset_m, X_WE.yaw}; }
Box GlobalBox(const Box& box_W) {
  Box box_G = box_W;
  box_G.center.x() = box_W.center.x() + kExportGlobalOffset_m;
  box_G.center.y() = box_W.center.y() + kExportGlobalOffset_m;
  return box_G;
}

// One expert drive and what renders and voxelises it.
struct ExpertDrive {
  ScenarioSpec spec;
  std::unique_ptr<TrafficSim> sim;
  std::unique_ptr<RenderScene> scene;
  std::unique_ptr<Rasteriser> raster;  ///< its OpenGL context made after SUMO started
  Voxeliser voxeliser;
  CameraRig rig;  ///< at the export resolution
  std::vector<CameraImages> views;  ///< reused: no page faults per keyframe
  Occ3dLabels labels;
};

std::unique_ptr<ExpertDrive> StartDrive(const GenExportOptions& options, const SuiteEntry& entry) {
  auto drive = std::make_unique<ExpertDrive>();
  drive->spec = LoadScenario(entry.scenario_file);
  SimSetup setup = MaterialiseScenario(drive->spec, entry.seed, options.CacheDir());
  setup.expert_drives_ego = true;
  if (options.max_duration_s > 0) setup.duration_s = std::min(setup.duration_s, options.max_duration_s);
  drive->sim = TrafficSim::Start(setup);
  SceneConfig scene_config;
  scene_config.seed = entry.seed;
  drive->scene = std::make_unique<RenderScene>(drive->sim->static_map(), scene_config);
  drive->raster = std::make_unique<Rasteriser>();
  drive->rig = NuScenesRig().Scaled(options.width, options.height);
  return drive;
}

// The scene's tables before its first keyframe: log, map (its mask file
// written once per distinct network) and cameras.
NuSceneTablesBuilder StartTables(const std::string& out_dir, const std::string& scene_name, const ExpertDrive& drive) {
  NuSceneTablesBuilder tables(scene_name, drive.spec.name);
  const MapMask mask = DrivableAreaMask(drive.sim->static_map(), kExportGlobalOffset_m, drive.spec.file);
  tables.AddMap(WriteExportMapMask(out_dir, mask));
  tables.AddCameras(drive.rig);
  return tables;
}

// The rendered views of the current keyframe: image files and their rows.
void ExportViews(const std::string& out_dir, const std::string& scene_name, int64_t ts_us, const Pose2& X_GE,
                 const std::vector<CameraImages>& views, NuSceneTablesBuilder* tables) {
  for (const CameraImages& im : views) {
    const ExportImagePaths paths = ExportImagePathsOf(scene_name, im.camera_name, ts_us);
    WriteRgbImage(out_dir + "/" + paths.rgb_jpg, im);
    WriteDepthPngMm(out_dir + "/" + paths.depth_png, im);
    WriteSemanticPng(out_dir + "/" + paths.semantic_png, im);
    tables->AddCameraImage(im.camera_name, paths.rgb_jpg, im.width, im.height, X_GE);
  }
}

// Agents and props of the state, boxes in the global frame, with their voxels.
std::vector<ExportObject> AnnotatedObjects(const WorldState& state, const StaticMap& map, const Occ3dLabels& labels) {
  const Pose2 X_EW = state.ego.X_WE.Inverse();
  std::vector<ExportObject> objects;
  auto add = [&](const std::string& id, Occ3dClass cls, const Box& box_W, double speed_mps, bool parked) {
    const Box box_E = box_W.TransformedBy(X_EW);
    objects.push_back({id, cls, GlobalBox(box_W), speed_mps, parked,
                       CountBoxVoxels(labels.semantics, labels.mask_camera, labels.mask_lidar, box_E)});
  };
  for (const AgentState& a : state.agents) add(a.id, a.cls, a.box_W, a.speed_mps, false);
  for (const StaticObstacle& p : map.props()) add("prop:" + p.id, p.cls, p.box_W, 0.0, true);
  return objects;
}

// Renders, voxelises and writes the keyframe at `state`.
void ExportKeyframe(const std::string& out_dir, const std::string& scene_name, int64_t base_us, ExpertDrive* drive,
                    NuSceneTablesBuilder* tables) {
  const WorldState& state = drive->sim->state();
  drive->scene->Update(state);
  const int64_t ts_us = base_us + static_cast<int64_t>(std::llround(state.t_s * 1e6));
  const std::string sample_token = tables->AddKeyframe(ts_us);
  drive->raster->Render(*drive->scene, drive->rig, &drive->views);
  drive->voxeliser.Compute(*drive->scene, NuScenesRig(), &drive->labels);
  ExportViews(out_dir, scene_name, ts_us, GlobalPose(state.ego.X_WE), drive->views, tables);
  const Occ3dLabels& labels = drive->labels;
  const Occ3dLabelArrays arrays{labels.semantics.labels, labels.mask_lidar, labels.mask_camera};
  WriteOcc3dLabels(out_dir + "/" + ExportLabelsPath(scene_name, sample_token), arrays);
  for (const ExportObject& o : AnnotatedObjects(state, drive->sim->static_map(), labels)) tables->AddAnnotation(o);
}

}  // namespace

size_t GenerateScene(const GenExportOptions& options, const SuiteEntry& entry, size_t entry_index) {
  options.Validate();
  const std::string scene_name = entry.run_id();
  const std::string part_dir = options.out_dir + "/.parts/" + scene_name;
  std::unique_ptr<ExpertDrive> drive = StartDrive(options, entry);
  NuSceneTablesBuilder tables = StartTables(options.out_dir, scene_name, *drive);
  const int64_t base_us = ExportSceneStart_us(entry_index);
  while (true) {
    if (drive->sim->state().step % kStepsPerKeyframe == 0) ExportKeyframe(options.out_dir, scene_name, base_us, drive.get(), &tables);
    if (drive->sim->Finished()) break;
    drive->sim->Step();
  }
  const NuScenesTables t = tables.Finish(drive->spec.description);
  WriteNuScenes(part_dir, "tables", t);
  WriteFileAtomic(part_dir + "/done", std::to_string(t.sample.size()) + "\n");
  return t.sample.size();
}

}  // namespace occloop
