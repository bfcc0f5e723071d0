// Occupancy metrics (docs/metrics.md, "3D occupancy prediction" and "4D occupancy
// forecasting"): an 18 x 18 confusion matrix summed over the whole set (never
// averaged per sample), per-class IoU, mIoU and geometric IoU.
//
// - Per-class IoU_c = TP / (TP + FP + FN) for c in 0..16, NaN when c occurs
//   in neither prediction nor ground truth over the whole set.
// - mIoU = mean of the non-NaN IoU_c (NaN-mean), NaN if all are NaN.
// - IoU (geometry) = binary IoU of "occupied" (label != 17) over the same voxels.
// - 3D prediction: voxels with mask_camera != 0 only; 4D forecasting: the
//   full grid, one matrix per horizon (1, 2, 3 s), Avg = mean of the three.
//   The Copy&Paste baseline passes the prediction at t for every horizon.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <vector>

#include "core/occ3d.h"

namespace occloop {

/// Mean of the non-NaN values of v[0..n); NaN when all are NaN (or n == 0).
double NanMean(const double* v, int n);

class OccupancyConfusion {
 public:
  /// Adds one sample: `pred`, `gt` (and `mask` when given) hold `n` voxels;
  /// a voxel counts when mask is null or mask[i] != 0.
  /// @throws std::invalid_argument naming the index and value of a label > 17.
  void Add(const uint8_t* pred, const uint8_t* gt, size_t n, const uint8_t* mask = nullptr);
  /// @throws std::invalid_argument when the sizes differ.
  void Add(const std::vector<uint8_t>& pred, const std::vector<uint8_t>& gt,
           const std::vector<uint8_t>* mask = nullptr);
  void Merge(const OccupancyConfusion& other);

  /// Voxels with ground truth `gt` predicted as `pred`.
  uint64_t count(int gt, int pred) const { return counts_[gt * kNumOcc3dClasses + pred]; }
  int samples() const { return samples_; }

  std::array<double, kNumOccupiedClasses> ClassIoU() const;
  double MeanIoU() const;
  double GeometricIoU() const;
  /// {"samples", "miou", "iou", "class_iou": {"<class name>": value|null}} (rounded 1e-6).
  nlohmann::json ToJson() const;

 private:
  std::array<uint64_t, kNumOcc3dClasses * kNumOcc3dClasses> counts_{};
  int samples_ = 0;
};

/// 4D forecasting at 1, 2, 3 s, no mask.
class ForecastAccumulator {
 public:
  static constexpr int kHorizons = 3;
  /// One sample: the forecasts and ground truths at t+1 s, t+2 s, t+3 s (all
  /// three must exist; a sample lacking a future keyframe is not added).
  void Add(const std::array<const std::vector<uint8_t>*, kHorizons>& pred,
           const std::array<const std::vector<uint8_t>*, kHorizons>& gt);
  const OccupancyConfusion& horizon(int h) const { return per_horizon_.at(h); }
  double MeanIoUAt(int h) const { return per_horizon_.at(h).MeanIoU(); }
  double IoUAt(int h) const { return per_horizon_.at(h).GeometricIoU(); }
  double AvgMeanIoU() const;
  double AvgIoU() const;
  /// {"samples", "miou_1s", "miou_2s", "miou_3s", "miou_avg", "iou_1s", ..., "iou_avg"}.
  nlohmann::json ToJson() const;

 private:
  std::array<OccupancyConfusion, kHorizons> per_horizon_;
};

}  // namespace occloop
