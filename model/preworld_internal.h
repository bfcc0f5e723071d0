// Shared between the torch sources of model/ (and tests/model): network
// inputs from an Observation, prediction with a net, checkpoints, label
// resampling between the model grid and the Occ3D grid. Includes torch.
#pragma once

#include <torch/torch.h>

#include <string>

#include "model/preworld_model.h"
#include "model/preworld_net.h"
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

/// Eval-mode prediction (no grad): 6 forecast steps, occupancy at steps
/// 0, 2, 4, 6 (t .. t+3 s) upsampled to the Occ3D grid, trajectory.
Status PredictWithNet(PreWorldNetImpl& net, OccupancySource source, const Observation& obs, Prediction* out);

/// Nearest-neighbour upsampling of model-grid labels [X, Y, Z] to the Occ3D grid.
std::vector<uint8_t> UpsampleLabels(const torch::Tensor& labels, const OccGridSpec& model_grid);

/// Occ3D labels -> model grid [X, Y, Z] int64: a block is occupied when any
/// of its voxels is, with the most frequent occupied class (ties: lower id).
torch::Tensor DownsampleLabels(const OccupancyGrid& occ, const OccGridSpec& model_grid);

struct CheckpointMeta {
  PreWorldConfig config;
  std::string stage;  ///< "init", "pretrain", "finetune"
  int epoch = 0;
};

void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, PreWorldNetImpl& net,
                    torch::optim::Optimizer* optimizer);
/// Reads only the metadata. @throws InputError.
CheckpointMeta ReadCheckpointMeta(const std::string& path);
/// Loads parameters (and optimizer state when given and present).
/// @throws InputError.
void LoadCheckpointWeights(const std::string& path, PreWorldNetImpl& net, torch::optim::Optimizer* optimizer);

}  // namespace occloop::model
