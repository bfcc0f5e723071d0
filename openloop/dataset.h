// A nuScenes v1.0 / Occ3D tree seen as a sequence of evaluation samples (one
// per keyframe of the selected scenes, in tree scene order then time order),
// with what each metric needs: the model's Observation and the ground truth.
//
// Frames and conventions (docs/architecture.md): a keyframe's ego pose X_WE is the
// ego_pose of its LIDAR_TOP keyframe sample_data (what Occ3D and ST-P3 use),
// or CAM_FRONT's when the tree has no lidar (an `occloop gen` export), or the
// first keyframe channel in name order. Everything below is in the ego frame E
// at the sample time t (x forward, y left, rear axle, metres).
//
// - Occupancy ground truth: OCC/<scene name>/<sample token>/labels.npz at
//   keyframes t, t+2, t+4, t+6 (t, t+1 s, t+2 s, t+3 s).
// - Planning ground truth (docs/metrics.md, Table 3): the ego positions at keyframes
//   t+1..t+6, and the agent boxes of every instance annotated at t, followed
//   through sample_annotation.next to the keyframes t..t+6 (absent where the
//   chain has no annotation for that keyframe).
// - Route command (ST-P3's get_gt_trajectory): the lidar origin at t+3 s in the
//   ego axes at t; right when it lies >= 2 m to the right, left when >= 2 m to
//   the left, else straight (ST-P3 reads x of its LIDAR_TOP frame, whose x axis
//   points right; this uses the ego's right axis, the same for nuScenes' lidar
//   mounting). Straight when t+6 does not exist (ST-P3 pads with zeros).
// - Ego state (model::MakeEgoState): per keyframe t-4..t the planar velocity
//   and yaw rate from the ego poses (backward difference to the previous
//   keyframe over the timestamp difference, expressed in that keyframe's ego
//   frame; at a scene's first keyframe the forward difference to the next;
//   zero in a one-keyframe scene).
// - RayIoU origins: every keyframe of the scene's lidar origin (ego pose o
//   LIDAR_TOP calibrated_sensor; core LidarTopInEgo() for a tree without
//   lidar), in E, chosen with SelectRayOrigins.
// - Observation: the six cameras in NuScenesRig order, intrinsics from
//   calibrated_sensor.camera_intrinsic at sample_data width x height, X_EC
//   from calibrated_sensor; history keyframes t-1..t-k newest first, the oldest
//   available repeated at a scene start.
//
// Thread safety: all const methods may be called concurrently.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "core/geometry.h"
#include "core/trajectory.h"
#include "datasets/nuscenes.h"
#include "metrics/open_loop.h"
#include "model/world_model.h"

namespace occloop::openloop {

/// Why a sample is left out of a metric: a short category (counted) and the
/// full message naming the file and field.
struct SkipReason {
  std::string category;
  std::string message;
};

/// The Occ3D class that stands for a nuScenes category in the collision
/// protocols (vehicles, cycles and pedestrians are dynamic; vehicle.emergency.*
/// count as car, as ST-P3 keeps every "vehicle" category; the rest "others").
Occ3dClass Occ3dClassOfCategory(const std::string& category_name);

/// The route command ST-P3 derives from the lidar origin's position at t+3 s
/// in the ego axes at t (p_E relative to the lidar origin at t).
model::RouteCommand Stp3Command(const Vec2& lidar_displacement_E);

/// Ground truth of one sample. Absent parts carry their SkipReason.
struct SampleGroundTruth {
  std::string token, scene_name;
  /// Labels at t, t+1 s, t+2 s, t+3 s (semantics [x][y][z], masks 0/1).
  std::array<std::optional<Occ3dLabelArrays>, 4> labels;
  std::array<SkipReason, 4> label_missing;  ///< why labels[h] is absent
  bool full_future = false;                 ///< keyframes t+1..t+6 exist
  Trajectory trajectory;                    ///< GT ego trajectory (valid when full_future)
  /// The ego's velocity at t in its frame, from the previous keyframe's pose
  /// (a backward difference: no future in it); absent for a scene's first keyframe.
  std::optional<Vec2> v_E_mps;
  std::vector<AgentTrack> agents;           ///< boxes at t..t+6 in E
  std::vector<Vec3> ray_origins_E;          ///< selected (SelectRayOrigins)
};

class OpenLoopDataset {
 public:
  /// Reads DATAROOT/VERSION/*.json. `scenes` empty = every scene of the tree;
  /// names the tree lacks are counted in missing_scenes() (and logged once).
  /// `occ_dir` holds <scene>/<token>/labels.npz.
  /// @throws InputError from the table reader (missing table, broken JSON,
  ///   bad field, dangling reference), or when no listed scene is in the tree.
  OpenLoopDataset(const std::string& dataroot, const std::string& version, const std::string& occ_dir,
                  const std::vector<std::string>& scenes);
  OpenLoopDataset(const OpenLoopDataset&) = delete;
  OpenLoopDataset& operator=(const OpenLoopDataset&) = delete;

  size_t size() const { return samples_.size(); }
  const std::string& token(size_t i) const;
  const std::string& scene_name(size_t i) const;
  const std::vector<std::string>& missing_scenes() const { return missing_scenes_; }
  size_t num_scenes() const { return scenes_.size(); }
  const NuScenesTables& tables() const { return *tables_; }
  const std::string& occ_dir() const { return occ_dir_; }

  /// The labels.npz path of sample i's keyframe `offset` ahead (0 = t).
  std::string LabelsPath(size_t i, int offset = 0) const;

  /// Loads labels and builds the planning ground truth. Never throws for bad
  /// data: problems become SkipReasons in the result, and *fatal (when given)
  /// is set when the sample cannot be used at all (no ego pose).
  SampleGroundTruth LoadGroundTruth(size_t i, std::optional<SkipReason>* fatal = nullptr) const;

  /// Builds the model input with `history` history keyframes (images decoded
  /// from DATAROOT/<filename>, RGB). A missing camera row, missing intrinsics,
  /// an image that cannot be read or decoded, or one whose size disagrees with
  /// sample_data width/height comes back as a non-ok Status naming the file
  /// and field (category in *category when given).
  Status BuildObservation(size_t i, int history, model::Observation* obs, std::string* category = nullptr) const;

  /// The route command (ST-P3's rule above) and the 21-number ego state the
  /// Observation carries (model::MakeEgoState layout).
  model::RouteCommand Command(size_t i) const;
  model::EgoStateVector EgoState(size_t i) const;

  /// The ego pose X_WE of sample i's keyframe `offset` away, if it exists in the scene.
  std::optional<Isometry3> KeyframePose(size_t i, int offset) const;

 private:
  struct Keyframe {
    std::string token;
    int64_t timestamp_us = 0;
    bool has_pose = false;
    Isometry3 X_WE = Isometry3::Identity();
    Isometry3 X_EL = Isometry3::Identity();  ///< lidar in ego
  };
  struct Scene {
    std::string name;
    std::vector<Keyframe> keyframes;
  };
  struct SampleRef {
    size_t scene = 0;
    int keyframe = 0;
  };

  const Keyframe* KeyframeAt(size_t i, int offset) const;
  std::vector<model::EgoMotionSample> EgoMotion(size_t i) const;

  std::string dataroot_, occ_dir_;
  std::unique_ptr<NuScenesTables> tables_;
  std::unique_ptr<NuScenesIndex> index_;
  std::unordered_map<std::string, size_t> annotation_row_;
  std::unordered_map<std::string, Occ3dClass> instance_class_;
  std::vector<Scene> scenes_;
  std::vector<SampleRef> samples_;
  std::vector<std::string> missing_scenes_;
};

}  // namespace occloop::openloop
