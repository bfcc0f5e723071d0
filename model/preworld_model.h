// PreWorld and TorchScript models behind the WorldModel interface. Plain
// C++ (no torch types).
//
// Checkpoint file (`occloop train --out CKPT`): a torch serialize archive
// holding the config YAML (`config`), the stage that wrote it (`stage`:
// pretrain or finetune), completed epochs (`epoch`), the parameters and
// buffers (`model/...`) and the AdamW state (`optimizer/...`).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "model/config.h"
#include "model/world_model.h"

namespace occloop::model {

/// How a PreWorld model turns volume features into occupancy.
enum class OccupancySource {
  kAuto,           ///< the occupancy head after fine-tuning, PreWorld-S after pre-training only
  kHead,           ///< the occupancy head H
  kSelfSupervised  ///< PreWorld-S: density >= tau, argmax semantics
};

/// Loads a checkpoint written by `occloop train`; `threads` > 0 sets torch's
/// intra-op threads (0: the config's train.threads).
/// @throws InputError if the file is missing or not a PreWorld checkpoint.
std::unique_ptr<WorldModel> LoadPreWorldModel(const std::string& ckpt_path, int threads = 0,
                                              OccupancySource source = OccupancySource::kAuto);

/// A freshly initialised (untrained, torch seed config.train.seed) model.
std::unique_ptr<WorldModel> MakeUntrainedPreWorldModel(const PreWorldConfig& config,
                                                       OccupancySource source = OccupancySource::kHead);

/// Loads a TorchScript module with the contract of model/README.md.
/// @throws InputError if it cannot be loaded.
std::unique_ptr<WorldModel> LoadTorchScriptModel(const std::string& path);

/// Parameter count of PreWorld built from config.
int64_t PreWorldParameterCount(const PreWorldConfig& config);

}  // namespace occloop::model
