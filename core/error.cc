#include "core/error.h"

namespace occloop {

namespace {
std::string Compose(const std::string& file, const std::string& key, const std::string& message) {
  std::string out = file.empty() ? std::string("<input>") : file;
  if (!key.empty()) out += ": " + key;
  out += ": " + message;
  return out;
}
}  // namespace

InputError::InputError(std::string file, std::string key, const std::string& message)
    : std::runtime_error(Compose(file, key, message)), file_(std::move(file)), key_(std::move(key)) {}

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kInvalidInput: return "invalid_input";
    case StatusCode::kNotFound: return "not_found";
    case StatusCode::kTimeout: return "timeout";
    case StatusCode::kInfeasible: return "infeasible";
    case StatusCode::kNumericalError: return "numerical_error";
    case StatusCode::kInternal: return "internal";
  }
  return "unknown";
}

std::string Status::ToString() const {
  return ok() ? std::string("ok") : std::string(StatusCodeName(code_)) + ": " + message_;
}

}  // namespace occloop
