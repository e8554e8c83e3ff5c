#pragma once

// One structured log line per HTTP request: a JSON object on one line, for
// grep and log shippers alike. It holds the route template (not the raw
// path: ids would explode cardinality and the path is the caller's data),
// and never a token, an Authorization header or a body.

#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

namespace drc::http {

/// The fields of one request's log line.
struct RequestLogEntry {
  /// Wall-clock time the request finished, ISO 8601 UTC with milliseconds
  /// ("2025-01-31T12:00:00.123Z"); FormatRequestLogLine fills it when empty.
  std::string timestamp;
  /// The request id (as in X-Request-Id and the problem's `instance`).
  std::string request_id;
  /// The HTTP method.
  std::string method;
  /// The matched template ("/v1/controllers/{id}/step"), or "unmatched".
  std::string route;
  /// The HTTP status code sent.
  int status = 0;
  /// Time spent in HttpApplication::Handle, milliseconds.
  double duration_ms = 0;
  /// The first 12 hex digits of the owner key, "anonymous", or nullopt when
  /// the caller was not authenticated. A prefix of a SHA-256 reveals
  /// nothing about the token yet lets operators tell callers apart.
  std::optional<std::string> owner_fingerprint;
  /// Peer "address:port"; omitted when empty.
  std::string remote_address;
  /// Body sizes in bytes (sizes only: bodies are the caller's data).
  size_t request_bytes = 0;
  size_t response_bytes = 0;
  /// Why a 5xx happened when that is not in the response (an exception's
  /// text); nullopt otherwise.
  std::optional<std::string> error;
};

/// The entry as one JSON line without the trailing newline.
std::string FormatRequestLogLine(const RequestLogEntry& entry);

/// The current time as FormatRequestLogLine writes it.
std::string CurrentLogTimestamp();

/// Receives finished log lines (without newline). Called concurrently from
/// request threads unless wrapped: RequestLogger serializes calls.
using LogSink = std::function<void(std::string_view line)>;

/// Writes `line` and a newline to stderr in one call.
void WriteLogLineToStderr(std::string_view line);

/// Formats entries and hands them to a sink, one call at a time (a mutex),
/// so that a sink need not be thread-safe and lines never interleave.
class RequestLogger {
 public:
  /// Logs to `sink`, or to stderr when `sink` is empty.
  explicit RequestLogger(LogSink sink = {});
  /// Formats `entry` and writes it. Never throws (a failing sink is ignored:
  /// logging must not fail a request).
  void Log(const RequestLogEntry& entry);

 private:
  LogSink sink_;
  std::mutex mutex_;
};

}  // namespace drc::http
