// RayIoU (docs/metrics.md, "RayIoU"; SparseOcc's loaders/ray_metrics.py and its
// dvr ray marcher, reimplemented to give the same rays, distances and labels).
//
// Rays: SparseOcc's pitch list (-(pi/2 - atan(k)), k = 1..10, then extended by
// the last pitch step while the pitch is < 0.21 rad: 39 pitches) x azimuths
// 0..359 deg = 14 040 unit directions, stored as float32 as SparseOcc does.
// Origins: ego-frame ray origins (the scene keyframes' lidar positions in the
// current ego frame), chosen with SelectRayOrigins.
// Marching (per origin and ray, on the grid in voxel units, origin
// (p - [-40, -40, -1]) / 0.4 rounded to float32): a 3D DDA from the voxel
// int(origin) (truncation), stepping the axis with the smallest crossing
// parameter (ties: z over x, z over y, y over x, as SparseOcc's comparisons);
// the ray's distance is the parameter at which it leaves the first occupied
// (label != 17) voxel, its label that voxel's class; a ray that meets nothing
// ends where it leaves the grid, labelled with the last voxel's (free) label.
// Distances are scaled to metres (x 0.4).
// Scoring: rays whose ground-truth label is free are dropped; for each class c
// in 0..16 gt_c / pred_c count the rays labelled c, TP_c,th those labelled c in
// both with |d_pred - d_gt| < th for th = 1, 2, 4 m; counts summed over the
// set; IoU_c,th = TP / (gt + pred - TP) (NaN when 0/0); RayIoU@th = NaN-mean
// over classes; RayIoU = NaN-mean over all 3 x 17 values. No camera mask.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/occ3d.h"

namespace occloop {

/// nuScenes' LIDAR_TOP position in the ego frame (SparseOcc's comment value).
const Vec3& NuScenesLidarOrigin_E();

/// SparseOcc's 39 pitch angles (rad), ascending from about -pi/4.
std::vector<double> SparseOccRayPitches();
/// The 14 040 unit ray directions (pitch-major, azimuth 0..359 deg), float32 values.
const std::vector<std::array<float, 3>>& SparseOccRayDirections();

/// Keeps origins with |x| < 39 m and |y| < 39 m (ego frame) and, if more than 8
/// remain, picks 8 at indices round(linspace(0, n - 1, 8)) (numpy's rounding).
std::vector<Vec3> SelectRayOrigins(const std::vector<Vec3>& origins_E);

struct RayHit {
  double distance_m = 0.0;
  uint8_t label = kFreeLabel;
};

/// Casts every direction from `origin_E` through `labels` ([x][y][z] C order
/// on `spec`). @throws std::invalid_argument on a size mismatch.
void CastRays(const std::vector<uint8_t>& labels, const OccGridSpec& spec, const Vec3& origin_E,
              const std::vector<std::array<float, 3>>& directions, std::vector<RayHit>* hits);

class RayIoUAccumulator {
 public:
  static constexpr int kThresholds = 3;
  static constexpr std::array<double, kThresholds> kThresholds_m = {1.0, 2.0, 4.0};

  explicit RayIoUAccumulator(OccGridSpec spec = Occ3dGrid());
  /// One sample: prediction and ground truth on the grid, ray origins in the
  /// sample's ego frame (already selected). @throws std::invalid_argument on
  /// size mismatches or no origin.
  void AddSample(const std::vector<uint8_t>& pred, const std::vector<uint8_t>& gt, const std::vector<Vec3>& origins_E);

  int samples() const { return samples_; }
  uint64_t gt_count(int c) const { return gt_cnt_.at(c); }
  uint64_t pred_count(int c) const { return pred_cnt_.at(c); }
  uint64_t tp_count(int th, int c) const { return tp_cnt_.at(th).at(c); }
  std::array<double, kNumOccupiedClasses> ClassIoU(int threshold_index) const;
  double RayIoUAt(int threshold_index) const;
  double RayIoU() const;
  /// {"samples", "rayiou", "rayiou_1m", "rayiou_2m", "rayiou_4m", "class_rayiou": {"<class>": [@1, @2, @4]}}.
  nlohmann::json ToJson() const;

 private:
  OccGridSpec spec_;
  int samples_ = 0;
  std::array<uint64_t, kNumOccupiedClasses> gt_cnt_{}, pred_cnt_{};
  std::array<std::array<uint64_t, kNumOccupiedClasses>, kThresholds> tp_cnt_{};
  std::vector<RayHit> pred_hits_, gt_hits_;
};

}  // namespace occloop
