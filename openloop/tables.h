// Per-sample scores and the paper's tables (docs/metrics.md):
//   Table 1  occupancy at t over mask_camera: per-class IoU (0..16), mIoU, IoU;
//   RayIoU   @1/@2/@4 m and their mean (SparseOcc), no mask;
//   Table 2  4D forecasting at 1/2/3 s and Avg, full grid, one confusion per
//            horizon; with copy_paste a second row: the prediction at t copied
//            to every horizon (the Copy&Paste baseline of the same model);
//   Table 3  L2 (stp3, at) and collision (stp3 grid, exact FCL) at 1/2/3 s and Avg;
//            with constant_velocity the same for the ego's velocity at t held
//            for 3 s (a straight line, the baseline on the same samples).
// Occupancy numbers are printed and written in percent (x 100), L2 in metres,
// collision rates in percent. Confusion matrices and ray counts are summed over
// the set; planning samples are added in sample order, so totals do not depend
// on how many workers scored them.
//
// A sample enters a metric only when it has what the metric needs:
//   occupancy, rayiou  prediction and labels at t;
//   forecast           six future keyframes, labels at t+2/t+4/t+6 and the
//                      three forecasts (copy-paste: the prediction at t);
//   planning           six future keyframes and a predicted trajectory.
// Otherwise it is counted under that metric with the reason's category.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "metrics/occupancy.h"
#include "metrics/open_loop.h"
#include "metrics/ray_iou.h"
#include "openloop/dataset.h"
#include "openloop/predictor.h"

namespace occloop::openloop {

/// The metric names used for skip counts and in tables.json.
inline const std::array<const char*, 6> kMetricNames = {"occupancy", "rayiou", "forecast", "forecast_copy_paste",
                                                        "planning", "planning_constant_velocity"};

/// The baselines scored beside the model on the same samples.
struct Baselines {
  bool copy_paste = false;         ///< Table 2: the prediction at t copied to 1/2/3 s
  bool constant_velocity = false;  ///< Table 3: the ego's velocity at t held for 3 s
};

/// The ego's velocity at t held for 3 s: waypoint k at v (0.5 k) s.
Trajectory ConstantVelocityTrajectory(const Vec2& v_E_mps);

/// RayIoU counts summed over samples (RayIoUAccumulator's counts, mergeable).
/// IoU_c,th = TP / (gt + pred - TP), NaN when 0 / 0; RayIoU@th = NaN-mean over
/// the 17 classes; RayIoU = NaN-mean over all 3 x 17 (as RayIoUAccumulator).
struct RayCounts {
  int samples = 0;
  std::array<uint64_t, kNumOccupiedClasses> gt{}, pred{};
  std::array<std::array<uint64_t, kNumOccupiedClasses>, RayIoUAccumulator::kThresholds> tp{};

  static RayCounts Of(const RayIoUAccumulator& acc);
  void Merge(const RayCounts& o);
  double ClassIoU(int threshold_index, int cls) const;
  double RayIoUAt(int threshold_index) const;
  double RayIoU() const;
};

/// One sample's contribution to every metric.
struct SampleScore {
  std::string token;
  std::optional<OccupancyConfusion> occupancy;
  std::optional<RayCounts> ray;
  std::optional<std::array<OccupancyConfusion, 3>> forecast, forecast_copy_paste;
  std::optional<OpenLoopSample> planning;
  /// The constant-velocity trajectory of the same sample (scored against
  /// planning's ground truth and agents); present only with planning.
  std::optional<Trajectory> planning_constant_velocity;
  /// metric name (kMetricNames) -> why this sample is not in it.
  std::map<std::string, SkipReason> skipped;

  /// Lossless JSON (counts sparse, doubles round-trip) for the resume journal.
  nlohmann::json ToJson() const;
  /// @throws InputError (file, key) on a malformed record.
  static SampleScore FromJson(const nlohmann::json& j, const std::string& file);
};

/// Scores one sample. `failure` (a whole-sample prediction failure, or no
/// ego pose) leaves the sample out of every metric with that reason.
SampleScore ScoreSample(const SampleGroundTruth& gt, const SamplePrediction& pred, const std::optional<SkipReason>& failure,
                        const Baselines& baselines);

/// A confusion matrix with exactly these counts and one sample (rebuilt
/// through OccupancyConfusion::Add, so the metric code stays the one definition).
OccupancyConfusion ConfusionFromCounts(const std::array<uint64_t, kNumOcc3dClasses * kNumOcc3dClasses>& counts);

/// Sums SampleScores (Add in sample order).
class OpenLoopTables {
 public:
  OpenLoopTables(std::string model_name, const Baselines& baselines);
  void Add(const SampleScore& s);

  int samples() const { return samples_; }
  const OccupancyConfusion& occupancy() const { return occ_; }
  const RayCounts& ray() const { return ray_; }
  const std::array<OccupancyConfusion, 3>& forecast() const { return fc_; }
  const std::array<OccupancyConfusion, 3>& forecast_copy_paste() const { return fc_cp_; }
  OpenLoopMetrics planning() const { return plan_.Finish(); }
  OpenLoopMetrics planning_constant_velocity() const { return plan_cv_.Finish(); }
  /// metric -> reason category -> samples.
  const std::map<std::string, std::map<std::string, int>>& skipped() const { return skipped_; }

  /// {"format": "occloop.openloop_tables/1", "model", "samples", "table1_occupancy",
  ///  "rayiou", "table2_forecast": [rows], "table3_planning", "skipped"}.
  nlohmann::json ToJson() const;
  /// The tables as Markdown (what `tables.md` holds and the CLI prints).
  std::string ToMarkdown() const;

 private:
  std::string model_name_;
  Baselines baselines_;
  int samples_ = 0;
  OccupancyConfusion occ_;
  RayCounts ray_;
  std::array<OccupancyConfusion, 3> fc_, fc_cp_;
  OpenLoopAccumulator plan_, plan_cv_;
  std::map<std::string, std::map<std::string, int>> skipped_;
};

}  // namespace occloop::openloop
