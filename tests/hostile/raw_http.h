#pragma once

// A deliberately naive HTTP/1.1 client for the hostile-request suite: it
// sends the exact bytes it is given (duplicate headers, broken framing,
// methods no library would send) on a fresh loopback connection and reads
// one response back, all within a deadline. Nothing here throws.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/status.h"

namespace drc::hostile {

/// One HTTP response as read off the socket, or why there is none.
struct RawResponse {
  /// The status code of the status line; 0 when no complete head arrived.
  int status = 0;
  /// Header names as sent (case kept) and values with surrounding spaces trimmed.
  std::vector<std::pair<std::string, std::string>> headers;
  /// The body: Content-Length bytes, or everything up to the close.
  std::string body;
  /// Ok when a complete response arrived; otherwise what went wrong:
  /// deadline-exceeded ("timed out after 15000 ms ..."), internal for a
  /// response head that does not parse, unavailable for a socket failure
  /// ("connect: Connection refused", "connection closed after 0 bytes").
  Status transport;
  /// Wall time from connect to the end of the response (or the failure).
  double seconds = 0;

  /// The first header of that name (case-insensitive), if any.
  std::optional<std::string> Header(std::string_view name) const;
};

/// Connects to 127.0.0.1:`port`, writes `request` (while reading, so that a
/// server answering before the body is complete is heard), and returns the
/// first response. Reads until the head and Content-Length bytes of body are
/// in, or until the server closes; the connection stays open after the last
/// byte (no half-close), so the server must answer on its own. `deadline`
/// bounds the whole exchange.
RawResponse SendRaw(int port, std::string_view request, std::chrono::milliseconds deadline);

/// A request head and body as bytes: "METHOD TARGET HTTP/1.1", Host,
/// `extra_headers` (each "Name: value", written as given), and for a
/// non-empty `body` or `with_length`, Content-Length; then
/// "Connection: close" and the body.
std::string BuildRequest(std::string_view method, std::string_view target,
                         const std::vector<std::string>& extra_headers, std::string_view body,
                         bool with_length = true);

}  // namespace drc::hostile
