#include "runner/model_runtime.h"

#include <cmath>
#include <limits>
#include <regex>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "model/config.h"
#include "model/preworld_model.h"
#include "runner/checkpoint_file.h"

namespace occloop {

namespace {

void SplitSpec(const std::string& spec, std::string* kind, std::string* arg) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos || colon + 1 >= spec.size()) {
    throw InputError("--model", spec,
                     "expected preworld:CKPT, preworld-untrained:CONFIG, torchscript:PATH or copy-paste:<model>");
  }
  *kind = spec.substr(0, colon);
  *arg = spec.substr(colon + 1);
}

}  // namespace

std::unique_ptr<model::WorldModel> LoadModelForRun(const std::string& spec, int threads) {
  if (threads < 1) throw std::invalid_argument("LoadModelForRun: threads must be >= 1, got " + std::to_string(threads));
  std::string kind, arg;
  SplitSpec(spec, &kind, &arg);
  if (kind == "preworld") return model::LoadPreWorldModel(arg, threads);
  if (kind == "preworld-untrained") {
    model::PreWorldConfig config = model::LoadPreWorldConfig(arg);
    config.train.threads = threads;
    return model::MakeUntrainedPreWorldModel(config);
  }
  if (kind == "torchscript") return model::LoadTorchScriptModel(arg);
  if (kind == "copy-paste") return model::MakeCopyPasteModel(LoadModelForRun(arg, threads));
  throw InputError("--model", spec,
                   "unknown model kind '" + kind + "' (expected preworld, preworld-untrained, torchscript or copy-paste)");
}

void ModelInputSize(const std::string& spec, int* width, int* height) {
  std::string kind, arg;
  SplitSpec(spec, &kind, &arg);
  if (kind == "copy-paste") return ModelInputSize(arg, width, height);
  if (kind == "preworld-untrained") {
    const model::PreWorldConfig config = model::LoadPreWorldConfig(arg);
    *width = config.image_width;
    *height = config.image_height;
    return;
  }
  if (kind == "preworld") {
    if (!FileExists(arg)) throw InputError(arg, "", "checkpoint file not found");
    const CheckpointImageSize size = ReadCheckpointImageSize(ReadFileToString(arg), arg);
    *width = size.width;
    *height = size.height;
    return;
  }
  if (kind == "torchscript") {
    throw InputError("--model", spec, "a TorchScript module takes any image size: give --render-size WxH");
  }
  throw InputError("--model", spec,
                   "unknown model kind '" + kind + "' (expected preworld, preworld-untrained, torchscript or copy-paste)");
}

std::map<int, FaultInjectingModel::Fault> FaultInjectingModel::ParseFaults(const std::string& text) {
  std::map<int, Fault> faults;
  const std::regex item("^([0-9]+):(status|nan)$");
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::smatch m;
    if (!std::regex_match(part, m, item)) {
      throw std::invalid_argument(std::string(kModelFaultTestHookEnv) + "=\"" + text +
                                  "\": expected <decision>:status|nan[,...], got \"" + part + "\"");
    }
    faults[std::stoi(m[1].str())] = m[2].str() == "status" ? Fault::kStatus : Fault::kNan;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return faults;
}

FaultInjectingModel::FaultInjectingModel(model::WorldModel* inner, std::map<int, Fault> faults)
    : inner_(inner), faults_(std::move(faults)) {
  if (inner_ == nullptr) throw std::invalid_argument("FaultInjectingModel: null inner model");
}

Status FaultInjectingModel::Predict(const model::Observation& obs, model::Prediction* out) {
  const int call = calls_++;
  Status status = inner_->Predict(obs, out);
  auto it = faults_.find(call);
  if (it == faults_.end() || !status.ok()) return status;
  if (it->second == Fault::kStatus) {
    return Status(StatusCode::kNumericalError, "NaN in the occupancy logits (" + std::string(kModelFaultTestHookEnv) + ")");
  }
  for (Vec2& p : out->trajectory.p_E) p = Vec2(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
  return Status::Ok();
}

}  // namespace occloop
