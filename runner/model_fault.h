// The model fault hook of the closed loop.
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
