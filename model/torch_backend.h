// The torch backend: every part of model/ that needs libtorch (the PreWorld
// network, its losses and training, checkpoints, TorchScript) is built into
// one shared library, liboccloop_torch.so, that occloop loads with dlopen on
// the first call that needs it. The functions declared in preworld_model.h,
// trainer.h and threads.h are plain C++ and forward to it.
//
// Why a plugin: linking libtorch costs every process about a second of
// start-up (its static initialisers register thousands of operators) and
// ~200 MB of mappings, whatever it runs. A sim-only batch worker, `score`,
// `check` and `report` never touch a model, so they never pay it.
//
// Where it is looked up: $OCCLOOP_TORCH_PLUGIN when set, else the path the
// build wrote it to (build/model/liboccloop_torch.so). A missing or
// unloadable plugin is one error line naming the path and dlerror().
//
// This header is the contract between the two halves: TorchBackend is a table
// of the entry points, returned by the plugin's extern "C"
// occloop_torch_backend(); kTorchBackendAbi changes whenever the table or a
// type it passes changes, and a plugin of another version is refused.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "model/config.h"
#include "model/preworld_model.h"
#include "model/trainer.h"
#include "model/world_model.h"

namespace occloop::model {

inline constexpr int kTorchBackendAbi = 4;
inline constexpr const char* kTorchPluginEnv = "OCCLOOP_TORCH_PLUGIN";

struct TorchBackend {
  int abi = 0;  ///< kTorchBackendAbi of the plugin's build
  std::unique_ptr<WorldModel> (*load_preworld)(const std::string& ckpt_path, int threads, OccupancySource source,
                                               std::optional<double> free_logit_margin);
  std::unique_ptr<WorldModel> (*make_untrained_preworld)(const PreWorldConfig& config, OccupancySource source);
  std::unique_ptr<WorldModel> (*load_torchscript)(const std::string& path);
  int64_t (*parameter_count)(const PreWorldConfig& config);
  CheckpointInfo (*read_checkpoint_info)(const std::string& ckpt_path);
  void (*rewrite_checkpoint_config)(const std::string& in_path, const PreWorldConfig& config,
                                    const std::string& out_path);
  TrainResult (*train)(const PreWorldConfig& config, const TrainOptions& options, const SampleSource& train,
                       const SampleSource* validation);
  void (*set_intra_op_threads)(int threads);
  int (*blas_threads)();
};

/// The loaded backend (dlopen on the first call; thread-safe).
/// @throws std::runtime_error naming the plugin path and dlerror() when it
///   cannot be loaded or is of another ABI version.
const TorchBackend& Torch();

/// Whether this process has loaded the torch backend (for tests and timing).
bool TorchBackendLoaded();

/// The plugin's own definitions, inside liboccloop_torch.so only.
namespace impl {
std::unique_ptr<WorldModel> LoadPreWorldModel(const std::string& ckpt_path, int threads, OccupancySource source,
                                              std::optional<double> free_logit_margin);
std::unique_ptr<WorldModel> MakeUntrainedPreWorldModel(const PreWorldConfig& config, OccupancySource source);
std::unique_ptr<WorldModel> LoadTorchScriptModel(const std::string& path);
int64_t PreWorldParameterCount(const PreWorldConfig& config);
CheckpointInfo ReadCheckpointInfo(const std::string& ckpt_path);
void RewriteCheckpointConfig(const std::string& in_path, const PreWorldConfig& config, const std::string& out_path);
TrainResult Train(const PreWorldConfig& config, const TrainOptions& options, const SampleSource& train,
                  const SampleSource* validation);
void SetIntraOpThreads(int threads);
int BlasThreads();
}  // namespace impl

}  // namespace occloop::model

extern "C" const occloop::model::TorchBackend* occloop_torch_backend();
