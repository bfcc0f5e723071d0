// Training samples streamed from a nuScenes/Occ3D tree written by `occloop gen`
// (model/trainer.h SampleSource).
//
// Layering: this file makes occloop_datasets depend on occloop_model's plain
// C++ sample types (model/training_data.h has no torch); model/ never includes
// datasets/, so there is no cycle, and the reader sits next to the table
// reader it builds on, where both `occloop train` and tests can use it.
//
// Tree (apps/cmd_gen.cc): DATAROOT/<version>/*.json tables, keyframe images
// DATAROOT/samples/CAM_*/<stem>.jpg (sample_data.filename), 2D labels
// DATAROOT/depth/CAM_*/<stem>.png (uint16 millimetres of camera z-depth,
// 0 = none) and DATAROOT/semantic/CAM_*/<stem>.png (uint8 Occ3D class, 17 =
// sky), Occ3D labels DATAROOT/gts/<scene name>/<sample token>/labels.npz.
//
// One sample per keyframe of the selected scenes, in the tables' scene order
// then time order (deterministic). Conventions, as the open-loop evaluator
// (openloop/dataset.h) uses them:
// - A keyframe's ego pose X_WE is the ego_pose of its CAM_FRONT keyframe
//   sample_data (LIDAR_TOP's when present).
// - Cameras in NuScenesRig order; intrinsics from calibrated_sensor at the
//   sample_data width x height, scaled to the requested image size; X_EC from
//   calibrated_sensor. Images are resized (area), 2D labels nearest-neighbour.
// - history: up to `history_frames` previous keyframes, newest first; future:
//   up to `future_frames` next keyframes (t + 0.5 s, t + 1 s, ...). Either list
//   stops at the scene's end or at the first keyframe whose required files
//   are missing.
// - future_trajectory.p_E[k] is the ego position at keyframe t+k+1 in the ego
//   frame at t (metres, x forward, y left); num_future_waypoints of them valid.
// - Ego state (model::MakeEgoState) from the poses of keyframes t-4..t: planar
//   velocity and yaw rate by backward difference over the timestamp difference
//   (forward difference at a scene's first keyframe, zero for one keyframe).
// - Route command (ST-P3): the lidar origin (calibrated LIDAR_TOP or core
//   LidarTopInEgo()) at keyframe t+6 in the ego axes at t relative to its
//   position at t: right when >= 2 m to the right, left when >= 2 m to the
//   left, else straight (also when t+6 does not exist).
// - Semantic label 17 (sky / nothing hit) becomes 255 (no label).
// - Occupancy: labels.npz semantics as an OccupancyGrid (Occ3D grid, centred on
//   the keyframe's planar ego pose, t_s relative to the sample), mask_camera
//   as camera_mask.
//
// Streaming: the constructor reads only the JSON tables (keeping a compact
// per-keyframe index, not the tables) and checks which files exist; Get()
// decodes the images and labels of one sample.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "datasets/splits.h"
#include "model/training_data.h"

namespace occloop {

class NuScenesIndex;
struct NuScene;
struct NuSample;

struct NuScenesSampleOptions {
  int image_width = 0;   ///< resize images and 2D labels to this (0 = as stored)
  int image_height = 0;
  int history_frames = 1;  ///< previous keyframes per sample (images + 2D labels when labels_2d)
  int future_frames = 6;   ///< next keyframes per sample (0..6)
  bool labels_2d = true;   ///< depth and semantics per camera (current, history, future)
  bool occupancy = true;   ///< labels.npz of the current and future keyframes
  std::string version;     ///< table folder "v1.0-..."; "" = the tree's only v1.0-* folder
  std::vector<std::string> scenes;  ///< scene names to use (a split); empty = all
  int max_scenes = -1;     ///< keep the first N selected scenes (-1 = all)
};


class NuScenesSampleSource final : public model::SampleSource {
 public:
  /// Reads the tables and indexes the keyframes. A keyframe lacking a file
  /// the options require (a camera's sample_data or image, a depth or
  /// semantic PNG with labels_2d, labels.npz with occupancy) is skipped and
  /// counted in skipped() (one warning summarises them).
  /// @throws InputError naming the file and field: no such folder, no or
  ///   several v1.0-* folders without `version`, a table error (ReadNuScenes),
  ///   a listed scene that is not in the tree, a bad option value.
  NuScenesSampleSource(const std::string& dataroot, const NuScenesSampleOptions& options);

  size_t size() const override { return samples_.size(); }
  /// @throws InputError naming the file: an image or label that cannot be
  ///   decoded, whose size differs from sample_data width/height, a semantic
  ///   class id above 17, or a malformed labels.npz.
  model::TrainingSample Get(size_t index) const override;

  const std::string& version() const { return version_; }
  size_t num_scenes() const { return scenes_.size(); }
  const std::string& scene_name(size_t index) const;
  /// Skipped keyframes per reason ("labels.npz missing", "2D labels missing",
  /// "camera missing", "image missing").
  const std::map<std::string, int>& skipped() const { return skipped_; }
  int num_skipped() const;

 private:
  struct CameraFile {
    std::string name, image, depth, semantic;  ///< paths under dataroot; depth/semantic "" when not derivable
    int width = 0, height = 0;
  };
  struct Keyframe {
    std::string token, labels_path;
    int64_t timestamp_us = 0;
    Isometry3 X_WE = Isometry3::Identity();
    Isometry3 X_EL = Isometry3::Identity();
    std::vector<CameraFile> cameras;  ///< rig order; empty when a camera is missing
    bool views_ok = false;            ///< every image (and 2D label when required) exists
    bool labels_ok = false;           ///< labels.npz exists (when required)
  };
  struct Scene {
    std::string name;
    CameraRig rig;  ///< at the stored resolution (first keyframe's calibration)
    std::vector<Keyframe> keyframes;
  };
  struct Ref {
    size_t scene = 0;
    int keyframe = 0;
  };

  /// Why a keyframe is not usable (reason "" when it is): one of skipped()'s
  /// reasons and a message naming the file.
  struct Skip {
    std::string reason, message;
  };

  /// One scene's keyframes; counts the skipped ones in skipped_ and keeps
  /// each reason's first message in first_missing.
  Scene ReadScene(const NuScenesIndex& index, const NuScene& scene, const CameraRig& ref_rig,
                  std::map<std::string, std::string>* first_missing);
  /// One keyframe (cameras in ref_rig's order); `rig` gets its cameras'
  /// calibration, `skip` why it is not usable.
  Keyframe ReadKeyframe(const NuScenesIndex& index, const std::string& scene_name, const NuSample& sample,
                        const CameraRig& ref_rig, CameraRig* rig, Skip* skip) const;
  bool Usable(const Keyframe& kf) const;
  model::TrainingFrame LoadFrame(const Keyframe& kf, const Keyframe& ref, bool views, bool labels_2d,
                                 bool occupancy) const;

  std::string dataroot_, version_;
  NuScenesSampleOptions options_;
  std::vector<Scene> scenes_;
  std::vector<Ref> samples_;
  std::map<std::string, int> skipped_;
};

}  // namespace occloop
