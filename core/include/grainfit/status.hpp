#pragma once
// Errors are values: library code returns a Status (or a Result<T>) that the caller can act on,
// and never aborts the process on bad input or on a diverging simulation.
#include <string>
#include <utility>
#include <variant>

namespace grainfit {

enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,  ///< bad input: a value out of its allowed range, a cell too small, ...
  kDiverged,         ///< the simulation blew up (NaN, runaway energy, excessive overlap)
  kNotConverged,     ///< a target (equilibrium, stress) was not reached within the step budget
  kIo,               ///< a file could not be read or written
};

class Status {
 public:
  Status() = default;
  static Status Ok() { return {}; }
  static Status Error(ErrorCode code, std::string message) { return Status(code, std::move(message)); }
  static Status Invalid(std::string message) { return Error(ErrorCode::kInvalidArgument, std::move(message)); }

  bool ok() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

/// The one message for an option out of its range, for every options struct's validate():
/// "<where>: <field> = <value> is out of range; allowed: <allowed>" (kInvalidArgument).
Status out_of_range(const char* where, const char* field, double value, const char* allowed);

/// A value or the error that prevented it.
template <class T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status error) : v_(std::move(error)) {}    // NOLINT
  bool ok() const { return std::holds_alternative<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T& value() & { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  const Status& status() const {
    static const Status ok_status;
    return ok() ? ok_status : std::get<Status>(v_);
  }

 private:
  std::variant<T, Status> v_;
};

}  // namespace grainfit
