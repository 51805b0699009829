// Status and StatusOr: how trajlib reports expected failures, in process and on the wire.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace trajlib {

/// Error codes. The numeric values are part of the wire contract: every reply carries one in its
/// `status` field (see trajlib.idl, which repeats them as constants). Never renumber.
enum class StatusCode : int32_t {
  kOk = 0,
  kInvalidArgument = 1,     ///< The request is malformed: NaN, wrong dimension, over-long string.
  kNotFound = 2,            ///< The named library, trajectory or segment does not exist.
  kAlreadyExists = 3,       ///< Creating something that exists.
  kFailedPrecondition = 4,  ///< The request is well-formed but the target's state forbids it
                            ///< (for example a policy query on an empty library).
  kDataLoss = 5,            ///< A stored record is corrupt.
  kDeadlineExceeded = 6,    ///< No reply within the caller's deadline.
  kUnavailable = 7,         ///< The server or a DDS peer is not reachable.
  kResourceExhausted = 8,   ///< A bound (message size, queue) was hit.
  kInternal = 9,            ///< A broken invariant or an unexpected library error.
  kIo = 10,                 ///< Operating-system or SQLite I/O failed.
  kUnimplemented = 11,      ///< The server does not offer this operation.
  kCancelled = 12,          ///< The operation was stopped (shutdown).
  kPermissionDenied = 13,   ///< The caller's role may not do this (a secured deployment:
                            ///< deploy/security/README.md).
};

/// Name of a code, e.g. "NOT_FOUND". Unknown values give "UNKNOWN".
std::string_view StatusCodeName(StatusCode code);

/// The result of an operation that can fail in an expected way. Cheap to copy when ok.
/// Thread-compatible (a const Status may be read from several threads).
class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  Status(StatusCode code, std::string message);
  Status(const Status&) = default;
  Status& operator=(const Status&) = default;
  Status(Status&&) noexcept = default;
  Status& operator=(Status&&) noexcept = default;

  static Status Ok() { return {}; }
  static Status InvalidArgument(std::string m) {
    return {StatusCode::kInvalidArgument, std::move(m)};
  }
  static Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
  static Status AlreadyExists(std::string m) { return {StatusCode::kAlreadyExists, std::move(m)}; }
  static Status FailedPrecondition(std::string m) {
    return {StatusCode::kFailedPrecondition, std::move(m)};
  }
  static Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
  static Status DeadlineExceeded(std::string m) {
    return {StatusCode::kDeadlineExceeded, std::move(m)};
  }
  static Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
  static Status ResourceExhausted(std::string m) {
    return {StatusCode::kResourceExhausted, std::move(m)};
  }
  static Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
  static Status Io(std::string m) { return {StatusCode::kIo, std::move(m)}; }
  static Status Unimplemented(std::string m) { return {StatusCode::kUnimplemented, std::move(m)}; }
  static Status Cancelled(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }
  static Status PermissionDenied(std::string m) {
    return {StatusCode::kPermissionDenied, std::move(m)};
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  bool IsNotFound() const { return code_ == StatusCode::kNotFound; }
  bool IsInvalidArgument() const { return code_ == StatusCode::kInvalidArgument; }

  /// "NOT_FOUND: library 'x' does not exist", or "OK".
  std::string ToString() const;

  /// The same code with `context + ": "` in front of the message.
  Status WithContext(std::string_view context) const;

  friend bool operator==(const Status& a, const Status& b) {
    return a.code_ == b.code_ && a.message_ == b.message_;
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// Either a value or a non-ok Status. Accessing value() of a non-ok StatusOr aborts.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(const T& value) : v_(value) {}            // NOLINT(runtime/explicit)
  StatusOr(T&& value) : v_(std::move(value)) {}      // NOLINT(runtime/explicit)
  StatusOr(Status status) : v_(std::move(status)) {  // NOLINT(runtime/explicit)
    if (std::get<Status>(v_).ok()) v_ = Status::Internal("StatusOr built from an ok Status");
  }
  StatusOr(const StatusOr&) = default;
  StatusOr& operator=(const StatusOr&) = default;
  StatusOr(StatusOr&&) noexcept = default;
  StatusOr& operator=(StatusOr&&) noexcept = default;

  bool ok() const { return std::holds_alternative<T>(v_); }
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(v_); }

  const T& value() const& { return Checked(); }
  T& value() & { return const_cast<T&>(Checked()); }
  T&& value() && { return std::move(const_cast<T&>(Checked())); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  const T& Checked() const;
  std::variant<T, Status> v_;
};

[[noreturn]] void AbortOnBadStatusOrAccess(const Status& status);

template <typename T>
const T& StatusOr<T>::Checked() const {
  if (!ok()) AbortOnBadStatusOrAccess(std::get<Status>(v_));
  return std::get<T>(v_);
}

}  // namespace trajlib

/// Returns the Status of `expr` from the enclosing function when it is not ok.
#define TRAJLIB_RETURN_IF_ERROR(expr)                  \
  do {                                                 \
    ::trajlib::Status _trajlib_status = (expr);        \
    if (!_trajlib_status.ok()) return _trajlib_status; \
  } while (false)

#define TRAJLIB_CONCAT_INNER(a, b) a##b
#define TRAJLIB_CONCAT(a, b) TRAJLIB_CONCAT_INNER(a, b)

/// `TRAJLIB_ASSIGN_OR_RETURN(auto x, MakeX());` declares x from an ok StatusOr or returns its
/// Status.
#define TRAJLIB_ASSIGN_OR_RETURN(lhs, expr) \
  TRAJLIB_ASSIGN_OR_RETURN_IMPL(TRAJLIB_CONCAT(_trajlib_statusor_, __LINE__), lhs, expr)
#define TRAJLIB_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                  \
  if (!tmp.ok()) return tmp.status();                 \
  lhs = std::move(tmp).value()
