// Error and status types. Contract violations throw std::invalid_argument /
// std::logic_error with the offending values; bad input files throw
// InputError (file, key, what was expected); expected outcomes are Status
// values.
#pragma once

#include <stdexcept>
#include <string>

namespace occloop {

/// A bad input file: one line naming the file, the key and what was expected.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string key, const std::string& message);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  std::string key_;
};

/// An error reported by the traffic simulator (SUMO), with the scenario file.
class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class StatusCode { kOk, kInvalidInput, kNotFound, kTimeout, kInfeasible, kNumericalError, kInternal };

const char* StatusCodeName(StatusCode code);

/// An expected outcome that is not a success: a value, never thrown.
class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

}  // namespace occloop
