#include "runner/model_fault.h"

#include <cmath>
#include <limits>
#include <regex>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"

namespace occloop {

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
