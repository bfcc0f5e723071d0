// Two-stage PreWorld training (docs/model.md "Losses", issue 5 "Training").
// Plain C++: samples are model/training_data.h; the implementation is in the
// torch backend (model/torch_backend.h), loaded on the first call.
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
#include <optional>
#include <string>
#include <vector>

#include "model/config.h"
#include "model/distributed.h"
#include "model/training_data.h"

namespace occloop::model {

struct EpochStats {
  int epoch = 0;            ///< 1-based, counting all epochs of this stage
  int forecast_steps = 0;
  double loss = 0.0;        ///< mean over the epoch's samples
  std::map<std::string, double> terms;
  double samples_per_s = 0.0;
  /// Validation scores (none without a validation set), as occloop openloop
  /// scores them (metrics/occupancy.h): the current frame's mIoU over
  /// mask_camera voxels (Table 1), and the forecast mIoU averaged over 1, 2,
  /// 3 s on the full grid (Table 2; samples with all three future labels).
  /// NaN when no class occurs in a score's voxels.
  std::optional<double> val_miou;
  std::optional<double> val_forecast_miou;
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
  /// Optimiser steps over this many consecutive batches of train.batch_size
  /// samples each (gradient accumulation; their gradients averaged, each
  /// batch's batch norm over its own samples). With data parallelism each
  /// rank runs `accumulate` batches per step: a step takes
  /// world_size * accumulate * batch_size samples of the shuffled order,
  /// rank r the r-th part.
  int accumulate = 1;
  /// Data parallelism (model/README.md "Data-parallel training"): gradients
  /// summed over the ranks and averaged over the batches of the step before
  /// clipping and the AdamW step, so every rank holds the same weights; rank
  /// 0 alone writes checkpoints; validation runs on every rank.
  DistributedOptions distributed;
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
