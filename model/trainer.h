// Two-stage PreWorld training (docs/model.md "Losses", issue 5 "Training").
// Plain C++: samples are core types; torch lives in trainer.cc.
//
// Pre-training supervises the attribute projection head through volume
// rendering with 2D labels (depth, semantics, RGB of the six cameras) at t
// and at each forecast step k (rays of keyframe t + k and of up to
// render.neighbor_frames neighbouring keyframes either side, moved into
// t + k's ego frame, without dynamic classes; one ray budget per step).
// Fine-tuning supervises the occupancy head with 3D labels (focal, Lovász,
// sem_scal, geo_scal) at t and each forecast step. Both stages supervise the
// trajectory branch (squared error of each step's offset), as the authors'.
// The loss reported and optimised is the mean over supervised steps of the
// weighted terms.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/camera_rig.h"
#include "core/occupancy.h"
#include "core/trajectory.h"
#include "model/config.h"
#include "model/world_model.h"

namespace occloop::model {

/// One camera's image and its 2D labels, all at the rig's resolution.
struct LabeledView {
  RgbImage image;
  std::vector<float> depth_m;     ///< camera z-depth per pixel, row-major; 0 = no label
  std::vector<uint8_t> semantic;  ///< Occ3D class 0..16 per pixel; 255 = no label
};

struct TrainingFrame {
  std::vector<LabeledView> views;             ///< rig order
  Isometry3 X_WE = Isometry3::Identity();     ///< ego pose in world
  bool has_occupancy = false;
  OccupancyGrid occupancy;                    ///< Occ3D labels in this frame's ego frame
  std::vector<uint8_t> camera_mask;           ///< Occ3D mask_camera (1 = observed); empty = all
};

struct TrainingSample {
  std::string token;
  CameraRig rig;                          ///< intrinsics at the views' resolution
  TrainingFrame current;
  std::vector<TrainingFrame> history;     ///< previous keyframes, newest first
  std::vector<TrainingFrame> future;      ///< t + 0.5 s, t + 1 s, ... (up to 6)
  EgoStateVector ego_state{};
  RouteCommand command = RouteCommand::kStraight;
  Trajectory future_trajectory;           ///< expert waypoints, ego frame at t
  int num_future_waypoints = 0;           ///< valid entries of future_trajectory
};

/// A source of training samples (an in-memory list, or a dataset tree).
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual size_t size() const = 0;
  /// @throws InputError when the sample cannot be read.
  virtual TrainingSample Get(size_t index) const = 0;
};

class InMemorySampleSource final : public SampleSource {
 public:
  explicit InMemorySampleSource(std::vector<TrainingSample> samples) : samples_(std::move(samples)) {}
  size_t size() const override { return samples_.size(); }
  TrainingSample Get(size_t index) const override { return samples_.at(index); }

 private:
  std::vector<TrainingSample> samples_;
};

/// The model input of a sample (images, rig, poses, ego state, command).
Observation ObservationFromSample(const TrainingSample& sample);

enum class TrainStage { kPretrain, kFinetune };
/// "pretrain" / "finetune". @throws InputError otherwise.
TrainStage ParseTrainStage(const std::string& name);
const char* TrainStageName(TrainStage stage);

/// Forecast steps supervised in 1-based `epoch` (the authors' curriculum, on
/// mmcv's 0-based runner.epoch e = epoch - 1): pre-train e <= 2 ? 2 :
/// min(e - 1, 6); fine-tune e <= 4 ? 2 : min((e - 3) / 2 + 1, 6).
int ForecastStepsForEpoch(TrainStage stage, int epoch);
/// The steps of 1-based `epoch` of `total_epochs` under `curriculum`
/// (TrainConfig::curriculum): "authors" is ForecastStepsForEpoch; "stretched"
/// runs the authors' epoch round((epoch - 1) (A - 1) / (total_epochs - 1)) + 1,
/// A = 9 (pre-training) or 18 (fine-tuning). @throws std::invalid_argument on
/// an unknown curriculum or epoch outside 1..total_epochs when stretched.
int CurriculumSteps(const std::string& curriculum, TrainStage stage, int epoch, int total_epochs);

/// Occupancy IoU per class accumulated over grids (Occ3D mIoU: classes 0..16
/// with a non-empty union, free excluded; voxels outside the mask skipped).
class MiouAccumulator {
 public:
  /// @throws std::invalid_argument when the grids' sizes differ.
  void Add(const OccupancyGrid& pred, const OccupancyGrid& gt, const std::vector<uint8_t>& mask);
  double Miou() const;  ///< 0 when no class was seen
  double Iou(int cls) const;

 private:
  std::vector<double> inter_ = std::vector<double>(kNumOcc3dClasses, 0.0);
  std::vector<double> uni_ = std::vector<double>(kNumOcc3dClasses, 0.0);
};

struct EpochStats {
  int epoch = 0;            ///< 1-based, counting all epochs of this stage
  int forecast_steps = 0;
  double loss = 0.0;        ///< mean over the epoch's samples
  std::map<std::string, double> terms;
  double samples_per_s = 0.0;
  double val_miou = -1.0;            ///< current-frame occupancy mIoU (-1: no validation)
  double val_forecast_miou = -1.0;   ///< mean mIoU over t+1, t+2, t+3 s
};

struct TrainOptions {
  TrainStage stage = TrainStage::kPretrain;
  std::string out_path;          ///< checkpoint written after every epoch
  std::string init_path;         ///< initial weights (fine-tuning from pre-training)
  bool resume = false;           ///< continue from out_path when it exists
  int epochs = -1;               ///< -1: the config's epochs for the stage
  int threads = 0;               ///< 0: config train.threads
  bool progress = true;          ///< log a progress line every few seconds
  /// Caps the curriculum's forecast steps (ForecastStepsForEpoch); -1: no cap.
  /// 0 supervises the current keyframe only (3D occupancy without forecasting,
  /// the paper's 3D-task setting).
  int max_forecast_steps = -1;
  /// Also write the checkpoint within an epoch when this many seconds have
  /// passed since the last one (0: at epochs' ends only). A resumed run
  /// continues the epoch at the next sample of its shuffled order and ends
  /// where an uninterrupted run ends, byte for byte.
  double checkpoint_every_s = 600.0;
  /// Stop (with a checkpoint) once this many seconds of training have passed,
  /// at the end of an optimiser step (0: no limit): for sessions and jobs
  /// with a wall-clock limit; `resume` continues.
  double time_limit_s = 0.0;
  std::function<void(const EpochStats&)> on_epoch;
};

struct TrainResult {
  std::vector<EpochStats> epochs;  ///< those completed by this call
  int64_t parameters = 0;
  bool stopped_by_time_limit = false;  ///< TrainOptions::time_limit_s ended the call mid-stage
  int stopped_epoch = 0;               ///< then: the epoch (1-based) it stopped in
  int64_t stopped_samples = 0, stopped_epoch_size = 0;  ///< ... after this many of its samples
};

/// Trains and writes a checkpoint after every epoch.
/// @throws InputError for an unreadable init/resume checkpoint or one whose
/// config differs in architecture; std::invalid_argument for an empty source.
TrainResult Train(const PreWorldConfig& config, const TrainOptions& options, const SampleSource& train,
                  const SampleSource* validation);

}  // namespace occloop::model
