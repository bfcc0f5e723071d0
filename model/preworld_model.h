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
#include <optional>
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
/// intra-op threads (0: the config's train.threads); free_logit_margin, when
/// given, replaces the embedded config's occ_head.free_logit_margin.
/// @throws InputError if the file is missing or not a PreWorld checkpoint.
std::unique_ptr<WorldModel> LoadPreWorldModel(const std::string& ckpt_path, int threads = 0,
                                              OccupancySource source = OccupancySource::kAuto,
                                              std::optional<double> free_logit_margin = std::nullopt);

/// What a checkpoint says about itself (ReadCheckpointInfo).
struct CheckpointInfo {
  PreWorldConfig config;       ///< the embedded config
  std::string stage;           ///< "init", "pretrain", "finetune"
  int epoch = 0;               ///< epochs completed
  int64_t epoch_samples = 0;   ///< > 0: written within epoch `epoch + 1`
  bool has_optimizer = false;  ///< carries AdamW's state (a training checkpoint)
  int64_t parameters = 0;      ///< scalar parameters of the network
};

/// @throws InputError if the file is missing or not a PreWorld checkpoint.
CheckpointInfo ReadCheckpointInfo(const std::string& ckpt_path);

/// Writes `out_path` (atomically; it may be `in_path`) with the weights,
/// stage and epoch of `in_path` and `config` as its embedded config. Only
/// inference settings (SetInferenceSetting) may differ from the embedded
/// config; the optimizer state is not carried (an inference checkpoint:
/// training from it with --init starts AdamW afresh, as it always does).
/// @throws InputError if the input is not a checkpoint or the config changes
///   anything else.
void RewriteCheckpointConfig(const std::string& in_path, const PreWorldConfig& config, const std::string& out_path);

/// A freshly initialised (untrained, torch seed config.train.seed) model.
std::unique_ptr<WorldModel> MakeUntrainedPreWorldModel(const PreWorldConfig& config,
                                                       OccupancySource source = OccupancySource::kHead);

/// Loads a TorchScript module with the contract of model/README.md.
/// @throws InputError if it cannot be loaded.
std::unique_ptr<WorldModel> LoadTorchScriptModel(const std::string& path);

/// Parameter count of PreWorld built from config.
int64_t PreWorldParameterCount(const PreWorldConfig& config);

}  // namespace occloop::model
