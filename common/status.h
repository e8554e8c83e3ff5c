#pragma once

#include <optional>
#include <string>
#include <utility>

namespace drc {

/// Why a call failed. The solver's own verdict on a problem (optimal,
/// infeasible, ...) is not a StatusCode: it is a SolveStatus in the result.
enum class StatusCode {
  kOk = 0,
  kInvalidArgument,    ///< The caller's input is wrong; `field` names where.
  kResourceExhausted,  ///< A size limit or a full queue.
  kDeadlineExceeded,   ///< The request's deadline passed before an answer.
  kNotFound,           ///< A named object does not exist.
  kInternal,           ///< A bug or an unexpected failure of a dependency.
  kUnavailable,        ///< Temporarily cannot serve (shutting down, worker died).
  kCancelled,          ///< The caller (or a shutdown) withdrew the request.
  kAborted,            ///< A concurrent change won (e.g. a stale revision); retry.
  kInsufficientStorage,  ///< The server's disk (or database) is full: not the caller's fault.
  kQuotaExceeded,        ///< The caller owns as many objects as its quota allows; `field` may name one.
  kUnauthenticated,      ///< The caller sent no valid credentials (HTTP 401).
};

/// Returns the stable lower-case name of `code` ("invalid_argument", ...).
const char* StatusCodeName(StatusCode code);

/// The outcome of a call: ok, or a code with a human message and, for bad
/// input, the location of the offending field as a JSON pointer relative to
/// the request ("/constraint/expr"). Cheap to copy; never throws.
class [[nodiscard]] Status {
 public:
  /// An ok status.
  Status() = default;
  /// A failed status; `code` must not be kOk.
  Status(StatusCode code, std::string message, std::string field = "")
      : code_(code), message_(std::move(message)), field_(std::move(field)) {}

  /// Shorthand for an invalid-argument status at `field`.
  static Status Invalid(std::string field, std::string message) {
    return Status(StatusCode::kInvalidArgument, std::move(message), std::move(field));
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  /// JSON pointer of the offending field; empty when not about one field.
  const std::string& field() const { return field_; }

  /// Returns this status with `prefix` prepended to the field path, so that
  /// an error found inside a nested object can be reported from the root.
  Status WithFieldPrefix(const std::string& prefix) const {
    Status copy = *this;
    copy.field_ = prefix + field_;
    return copy;
  }

  /// "invalid_argument at /a/0: message" (for logs and CLI errors).
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::string field_;
};

/// Ends the process with `status` on stderr: the value of a failed StatusOr
/// was used (a bug in the caller; a test that went on after a failed
/// EXPECT). A message instead of the undefined behaviour of an empty optional.
[[noreturn]] void AbortOnMissingValue(const Status& status);

/// A value or the Status that explains its absence.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  /// Holds `value`.
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  /// Holds the failure `status`; it must not be ok.
  StatusOr(Status status) : status_(std::move(status)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  /// The value; only valid when ok() (else the process ends with the
  /// status on stderr: AbortOnMissingValue).
  const T& value() const& { return Checked(); }
  T& value() & { return Checked(); }
  T&& value() && { return std::move(Checked()); }
  const T& operator*() const& { return Checked(); }
  T& operator*() & { return Checked(); }
  T&& operator*() && { return std::move(Checked()); }
  const T* operator->() const { return &Checked(); }
  T* operator->() { return &Checked(); }

 private:
  const T& Checked() const {
    if (!value_.has_value()) AbortOnMissingValue(status_);
    return *value_;
  }
  T& Checked() {
    if (!value_.has_value()) AbortOnMissingValue(status_);
    return *value_;
  }

  Status status_;
  std::optional<T> value_;
};

}  // namespace drc

/// Returns early from the enclosing function with the status of `expr` when
/// it is not ok. Works for functions returning Status or StatusOr<T>.
#define DRC_RETURN_IF_ERROR(expr)        \
  do {                                   \
    ::drc::Status drc_status_ = (expr);  \
    if (!drc_status_.ok()) return drc_status_; \
  } while (false)
