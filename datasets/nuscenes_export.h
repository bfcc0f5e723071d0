// Writing simulated scenes as a nuScenes v1.0 / Occ3D tree (the format side of
// `occloop gen`; the drives themselves are runner/gen_export.h).
//
// Layout of an export under DATAROOT:
//
//   <version>/*.json                         nuScenes tables (WriteNuScenes)
//   samples/CAM_*/<scene>__CAM_*__<us>.jpg   RGB keyframes
//   depth/CAM_*/<same stem>.png              uint16 millimetres, 0 = no surface
//   semantic/CAM_*/<same stem>.png           uint8 Occ3D class ids, 17 = sky
//   gts/<scene>/<sample_token>/labels.npz    Occ3D semantics + masks
//   maps/<token>.png                         the devkit's map mask (map_mask.h)
//
// Frames: "G" is the export's global frame, SUMO's world frame shifted by
// kExportGlobalOffset_m in x and y (map_mask.h). Ego poses are planar (z = 0).
// Tokens are NuToken(0, key) of keys built from the scene name, so the same
// drive gives the same bytes. Scene i of a suite starts at
// ExportSceneStart_us(i).
//
// No point cloud is exported: sample_annotation.num_lidar_pts holds the number
// of the instance's voxels the simulated lidar observed (mask_lidar), and
// visibility_token bins the share of its voxels in mask_camera
// (1: 0-40 %, 2: 40-60 %, 3: 60-80 %, 4: 80-100 %).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/box.h"
#include "core/camera_rig.h"
#include "core/geometry.h"
#include "core/occ3d.h"
#include "core/occupancy.h"
#include "datasets/map_mask.h"
#include "datasets/nuscenes.h"

namespace occloop {

/// Timestamp of scene `scene_index`'s first keyframe, in microseconds: scenes
/// are 1000 s apart from 2020-09-13 (1.6e15 us).
int64_t ExportSceneStart_us(size_t scene_index);

/// The nuScenes category name an Occ3D class is exported as.
const char* ExportCategoryName(Occ3dClass cls);

/// Files of one camera keyframe, relative to DATAROOT.
struct ExportImagePaths {
  std::string rgb_jpg, depth_png, semantic_png;
};
ExportImagePaths ExportImagePathsOf(const std::string& scene_name, const std::string& camera_name,
                                    int64_t timestamp_us);
/// gts/<scene>/<sample_token>/labels.npz, relative to DATAROOT.
std::string ExportLabelsPath(const std::string& scene_name, const std::string& sample_token);

/// A map row's token and file (relative to DATAROOT).
struct ExportMapFile {
  std::string token, filename;
};
/// Writes maps/<token>.png (token: of the PNG bytes, so one file per distinct
/// mask) unless it exists already.
ExportMapFile WriteExportMapMask(const std::string& dataroot, const MapMask& mask);

/// Voxels of an annotated box on the Occ3D grid.
struct BoxVoxelCount {
  int visible_pct = 0;   ///< share of the box's occupied voxels in mask_camera, 0-100 (0 without voxels)
  int lidar_voxels = 0;  ///< the box's occupied voxels in mask_lidar
};
/// Counts the occupied voxels inside `box_E` (ego frame of the grid; 0.2 m of
/// slack around the footprint) and those the masks mark observed.
BoxVoxelCount CountBoxVoxels(const OccupancyGrid& semantics, const std::vector<uint8_t>& mask_camera,
                             const std::vector<uint8_t>& mask_lidar, const Box& box_E);

/// An annotated object at one keyframe.
struct ExportObject {
  std::string id;        ///< stable over the scene: the instance
  Occ3dClass cls = Occ3dClass::kCar;
  Box box_G;             ///< global frame
  double speed_mps = 0.0;
  bool parked = false;   ///< a prop: "vehicle.parked" for vehicles
  BoxVoxelCount voxels;
};

/// The tables of one scene, built keyframe by keyframe: prev/next links,
/// instances and their first/last annotations are kept as rows are added.
/// Every scene carries the shared rows (categories, attributes, visibility
/// levels, the six camera sensors), so its tables read back on their own.
class NuSceneTablesBuilder {
 public:
  /// Starts the tables with the shared rows and the scene's log
  /// (logfile = scene name, location = `location`).
  NuSceneTablesBuilder(std::string scene_name, const std::string& location);

  /// A map row linked to this scene's log.
  void AddMap(const ExportMapFile& map);
  /// One calibrated_sensor row per camera of `rig` (at the export resolution).
  void AddCameras(const CameraRig& rig);
  /// Starts the next keyframe; returns its sample token.
  std::string AddKeyframe(int64_t timestamp_us);
  /// The current keyframe's image of one camera (its ego pose row included).
  void AddCameraImage(const std::string& camera_name, const std::string& rgb_filename, int width, int height,
                      const Pose2& X_GE);
  /// An annotation of the current keyframe.
  void AddAnnotation(const ExportObject& object);

  size_t keyframes() const { return tables_.sample.size(); }
  /// The tables with the scene row (description as given).
  /// @throws std::runtime_error when no keyframe was added.
  NuScenesTables Finish(const std::string& description) const;

 private:
  std::string Key(const std::string& what) const;
  std::string scene_name_, log_token_, scene_token_;
  NuScenesTables tables_;
  std::map<std::string, size_t> last_data_row_;  ///< channel -> sample_data row
  std::map<std::string, size_t> last_ann_row_;   ///< instance token -> sample_annotation row
  std::map<std::string, size_t> instance_row_;   ///< instance token -> instance row
};

/// Appends one scene's tables to `all`: per-scene tables are concatenated,
/// the shared ones (category, attribute, visibility, sensor, map) keep one row
/// per token, and a map row seen again gains the scene's log tokens.
void AppendSceneTables(const NuScenesTables& scene, NuScenesTables* all);

}  // namespace occloop
