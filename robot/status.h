// Status and Result<T>: the error channel for anything that is not a bug.
//
// Messages are written for a person to act on and name what and where
// ("worlds/lab.yaml:12: wall 'north' has 1 point, needs 2").
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "robot/check.h"

namespace omnimerge {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,   // bad value from a user, file or option
  kNotFound,          // missing file, sensor, key
  kDataLoss,          // corrupt, truncated or foreign data
  kUnavailable,       // device or resource not there now (may come back)
  kFailedPrecondition,
  kOutOfRange,
  kIo,                // operating-system level read/write failure
  kInternal,
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message)
      : code_(code), message_(std::move(message)) {}
  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "message" for errors, "ok" otherwise.
  std::string ToString() const { return ok() ? "ok" : message_; }
  // A copy whose message is prefixed by `context: `.
  Status WithContext(const std::string& context) const {
    return ok() ? *this : Status(code_, context + ": " + message_);
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
inline Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
inline Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
inline Status FailedPrecondition(std::string m) { return {StatusCode::kFailedPrecondition, std::move(m)}; }
inline Status OutOfRange(std::string m) { return {StatusCode::kOutOfRange, std::move(m)}; }
inline Status IoError(std::string m) { return {StatusCode::kIo, std::move(m)}; }
inline Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }

// A value or the Status that explains why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) {  // NOLINT
    OM_CHECK(!std::get<Status>(v_).ok());
  }

  bool ok() const { return std::holds_alternative<T>(v_); }
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(v_); }
  const T& value() const& { OM_CHECK(ok()); return std::get<T>(v_); }
  T& value() & { OM_CHECK(ok()); return std::get<T>(v_); }
  T&& value() && { OM_CHECK(ok()); return std::get<T>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace omnimerge

#define OM_CONCAT_INNER_(a, b) a##b
#define OM_CONCAT_(a, b) OM_CONCAT_INNER_(a, b)

#define OM_RETURN_IF_ERROR(expr)                         \
  do {                                                   \
    ::omnimerge::Status om_status_ = (expr);             \
    if (!om_status_.ok()) return om_status_;             \
  } while (0)

#define OM_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()

#define OM_ASSIGN_OR_RETURN(lhs, expr) \
  OM_ASSIGN_OR_RETURN_IMPL_(OM_CONCAT_(om_result_, __LINE__), lhs, expr)
