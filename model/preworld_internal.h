// Shared between the torch sources of model/ (and tests/model): network
// inputs from an Observation, prediction with a net, checkpoints, label
// resampling between the model grid and the Occ3D grid. Includes torch.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>

#include "model/preworld_model.h"
#include "model/preworld_net.h"
#include "model/trainer.h"
#include "model/world_model.h"

namespace occloop::model {

struct NetInputs {
  torch::Tensor images;     ///< [1, T, N, 3, H, W] in [0, 1] at network resolution
  torch::Tensor X_hist_cur; ///< [1, T - 1, 4, 4]  X_{E_h E_0}
  torch::Tensor ego_state;  ///< [1, 21]
};

/// Images (resized to the network resolution), history poses (missing
/// history repeats the oldest frame given, as BEVDet4D does at a scene
/// start), ego state; also sets the net's rig. Call ValidateObservation first.
NetInputs BuildNetInputs(PreWorldNetImpl& net, const Observation& obs);

/// [N, 3, H, W] float in [0, 1] from RGB images, resized to width x height.
torch::Tensor ImagesToTensor(const std::vector<const RgbImage*>& images, int width, int height);

/// Resolved occupancy source (kAuto -> head or PreWorld-S by stage).
OccupancySource ResolveSource(OccupancySource source, const std::string& stage);

/// LSS volumes (PreWorldNet::LiftFrame, before alignment and fusion) of the
/// keyframes seen by the last Predict, so that a Predict on the next keyframe
/// of the same episode reuses the previous call's current-frame volume as its
/// history volume instead of running the image encoder on it again.
///
/// Keying: the LSS volume is a function of the keyframe's images at network
/// resolution, the rig (intrinsics, X_EC) and the weights only (ego poses
/// enter later, in the alignment), so an entry is keyed by a 64-bit hash of
/// the exact float bytes of the network-resolution images and of the rig's
/// numbers. Invalidation: any change of images or rig misses (a new episode,
/// a history frame that is not the previous call's current frame); the cache
/// belongs to one net whose weights do not change (PreWorldModel, eval only);
/// it keeps the 1 + history_frames keyframes of the last call, nothing older.
struct LiftCache {
  struct Entry {
    uint64_t key = 0;
    torch::Tensor volume;  ///< [1, C, X, Y, Z]
  };
  std::vector<Entry> entries;
  int64_t hits = 0, misses = 0;  ///< keyframes reused / lifted, over all calls
};

/// A rig's numbers: per camera fx, fy, cx, cy, width, height and the 3 x 4
/// of X_EC (column-major). Equal numbers, same lift geometry.
std::vector<double> RigNumbers(const CameraRig& rig);

/// The LiftCache key of one keyframe: images [N, 3, H, W] float at network
/// resolution, and the rig they were taken with.
uint64_t LiftCacheKey(const torch::Tensor& images, const CameraRig& rig);

/// Eval-mode prediction (no grad): 6 forecast steps, occupancy at steps
/// 0, 2, 4, 6 (t .. t+3 s) upsampled to the Occ3D grid, trajectory. With a
/// cache, keyframes whose LSS volume it holds are not lifted again (the
/// result is the same as without it).
Status PredictWithNet(PreWorldNetImpl& net, OccupancySource source, const Observation& obs, Prediction* out,
                      LiftCache* cache = nullptr);

/// Nearest-neighbour upsampling of model-grid labels [X, Y, Z] to the Occ3D grid.
std::vector<uint8_t> UpsampleLabels(const torch::Tensor& labels, const OccGridSpec& model_grid);

/// Per-class probabilities [18, X, Y, Z] on the model grid, nearest-upsampled
/// to the Occ3D grid as Prediction::probabilities holds them (class-major).
std::vector<float> UpsampleProbabilities(const torch::Tensor& probabilities, const OccGridSpec& model_grid);

/// Occ3D labels -> model grid [X, Y, Z] int64: a block is occupied when any
/// of its voxels is, with the most frequent occupied class (ties: lower id).
torch::Tensor DownsampleLabels(const OccupancyGrid& occ, const OccGridSpec& model_grid);

/// BEVDet's depth labels for the LSS depth loss (LssDepthLoss): per camera and
/// feature pixel, the nearest labelled depth among the label pixels it covers
/// (pixel (x, y) of a W x H label image falls in feature pixel
/// (x * feat_w / W, y * feat_h / H)), as bin floor((d - depth_min) / step);
/// -1 where no pixel is labelled or the depth is outside the bins.
/// [N, feat_h, feat_w] int64.
torch::Tensor LssDepthBins(const TrainingFrame& frame, const CameraRig& rig, int64_t feat_h, int64_t feat_w,
                           const ViewTransformerConfig& view);

struct CheckpointMeta {
  PreWorldConfig config;
  std::string stage;  ///< "init", "pretrain", "finetune"
  int epoch = 0;      ///< epochs completed
  /// A checkpoint written within epoch `epoch + 1` (TrainOptions::
  /// checkpoint_every_s, time_limit_s): the samples of its shuffled order
  /// trained so far, and their summed loss terms ("loss" the total). 0 / empty
  /// at an epoch's end.
  int64_t epoch_samples = 0;
  std::map<std::string, double> epoch_sums;
};

void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, PreWorldNetImpl& net,
                    torch::optim::Optimizer* optimizer);
/// Reads only the metadata. @throws InputError.
CheckpointMeta ReadCheckpointMeta(const std::string& path);
/// Whether the checkpoint carries optimizer state. @throws InputError.
bool CheckpointHasOptimizer(const std::string& path);
/// Loads parameters (and optimizer state when given and present).
/// @throws InputError.
void LoadCheckpointWeights(const std::string& path, PreWorldNetImpl& net, torch::optim::Optimizer* optimizer);

}  // namespace occloop::model
