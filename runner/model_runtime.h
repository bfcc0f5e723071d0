// Loading the world model for a run and knowing its input size.
//
// Specs (--model):
//   "preworld:CKPT"                a checkpoint written by `occloop train`
//   "preworld-untrained:CONFIG"    freshly initialised PreWorld from a config
//                                  YAML (model/configs/*.yaml), torch seed
//                                  train.seed: deterministic weights, for
//                                  tests and latency benchmarks
//   "torchscript:PATH"             an external TorchScript module (model/README.md)
//   "copy-paste:<spec>"            the copy-paste baseline around <spec>
// A model is loaded once per worker process and used for every run it serves.
//
// Test hook (environment): OCCLOOP_TEST_MODEL_FAULT="<decision>:<kind>,..."
// makes the model fail at those 0-based decision indices of every episode:
// kind "status" returns kNumericalError, kind "nan" returns ok with NaN
// waypoints (what a diverged network gives). For the tests of the runner's
// handling of model failures; unset in normal use.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "model/world_model.h"

namespace occloop {

inline constexpr const char* kModelFaultTestHookEnv = "OCCLOOP_TEST_MODEL_FAULT";

/// @param threads torch intra-op threads (> 0).
/// @throws InputError for an unknown kind or a file that cannot be loaded.
std::unique_ptr<model::WorldModel> LoadModelForRun(const std::string& spec, int threads);

/// The per-camera image size the model takes: the config's image_width x
/// image_height for preworld (read from the checkpoint's embedded config) and
/// preworld-untrained, the inner model's for copy-paste.
/// @throws InputError for torchscript (it takes any size: give --render-size)
///   or a checkpoint without a readable embedded config.
void ModelInputSize(const std::string& spec, int* width, int* height);

/// A model wrapper that fails at chosen decision indices (the test hook);
/// counts Predict calls from 0 and restarts at ResetEpisode().
class FaultInjectingModel final : public model::WorldModel {
 public:
  enum class Fault { kStatus, kNan };
  /// Parses the hook's text. @throws std::invalid_argument naming it when malformed.
  static std::map<int, Fault> ParseFaults(const std::string& text);
  FaultInjectingModel(model::WorldModel* inner, std::map<int, Fault> faults);
  void ResetEpisode() { calls_ = 0; }
  Status Predict(const model::Observation& obs, model::Prediction* out) override;
  std::string Name() const override { return inner_->Name(); }
  int HistoryFrames() const override { return inner_->HistoryFrames(); }

 private:
  model::WorldModel* inner_;
  std::map<int, Fault> faults_;
  int calls_ = 0;
};

}  // namespace occloop
