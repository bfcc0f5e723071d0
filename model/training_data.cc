#include "model/training_data.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace occloop::model {

Observation ObservationFromSample(const TrainingSample& s) {
  Observation obs;
  obs.rig = s.rig;
  auto add = [&](const TrainingFrame& f) {
    ObservationFrame of;
    for (const auto& v : f.views) of.images.push_back(v.image);
    of.X_WE = f.X_WE;
    obs.frames.push_back(std::move(of));
  };
  add(s.current);
  for (const auto& h : s.history) add(h);
  obs.ego_state = s.ego_state;
  obs.command = s.command;
  return obs;
}

TrainStage ParseTrainStage(const std::string& name) {
  if (name == "pretrain") return TrainStage::kPretrain;
  if (name == "finetune") return TrainStage::kFinetune;
  throw InputError("--stage", name, "expected pretrain or finetune");
}

const char* TrainStageName(TrainStage stage) { return stage == TrainStage::kPretrain ? "pretrain" : "finetune"; }

int ForecastStepsForEpoch(TrainStage stage, int epoch) {
  if (epoch < 1) throw std::invalid_argument("ForecastStepsForEpoch: epochs are 1-based, got " + std::to_string(epoch));
  const int e = epoch - 1;  // mmcv's runner.epoch, from 0
  if (stage == TrainStage::kPretrain) return e <= 2 ? 2 : std::min(e - 1, 6);
  return e <= 4 ? 2 : std::min((e - 3) / 2 + 1, 6);
}

int CurriculumSteps(const std::string& curriculum, TrainStage stage, int epoch, int total_epochs) {
  if (curriculum == "authors") return ForecastStepsForEpoch(stage, epoch);
  if (curriculum != "stretched") throw std::invalid_argument("CurriculumSteps: unknown curriculum '" + curriculum + "'");
  if (epoch < 1 || epoch > total_epochs) {
    throw std::invalid_argument("CurriculumSteps: epoch " + std::to_string(epoch) + " outside 1.." +
                                std::to_string(total_epochs));
  }
  const int authors_epochs = stage == TrainStage::kPretrain ? 9 : 18;
  if (total_epochs == 1) return ForecastStepsForEpoch(stage, 1);
  const double e = static_cast<double>(epoch - 1) * (authors_epochs - 1) / (total_epochs - 1);
  return ForecastStepsForEpoch(stage, static_cast<int>(std::lround(e)) + 1);
}

}  // namespace occloop::model
