#pragma once

// GuardedServer: the httplib::Server that HttpServer runs, with drcd's own
// handling of each connection in front of httplib's request parser. httplib
// 0.11 reads a request head with a per-recv timeout only (a client that
// sends one byte every few seconds holds a thread indefinitely), counts no
// connections, and trusts the head's framing; this class
//  - counts each connection against ConnectionLimiter (per client address
//    and in total),
//  - reads the whole head itself within a total deadline and checks it with
//    InspectRequestHead (smuggling shapes, 413/414/431 at once, with
//    problem bodies),
//  - answers a connection over its limit only for the operational GETs
//    (/healthz, /readyz, /metrics) and with 503 otherwise, waiting the
//    shorter for its head the further it is over the limits,
//  - bounds the reading of a body in total as well as per recv,
// and then hands the checked head and the rest of the connection to
// httplib's process_request. Every wait is sliced so that stop() ends the
// connection threads within ~100 ms.
//
// Include only from .cc files: httplib.h clashes with Eigen (see
// http_server.h).

#include <httplib.h>

#include <chrono>
#include <cstddef>
#include <string>

#include "server/http/connection_limiter.h"
#include "server/http/http_application.h"
#include "server/http/http_server.h"
#include "server/http/request_head.h"

namespace drc::http {

/// An httplib::Server whose connections are guarded as the file comment
/// says, with the limits and timeouts of HttpServerOptions (a declared
/// Content-Length is limited to the application's max_body_bytes).
/// Configure and route it like any httplib::Server; `application` (which
/// must outlive it) answers what the guard refuses, so that those answers
/// are counted and logged like every other.
class GuardedServer final : public httplib::Server {
 public:
  GuardedServer(HttpApplication& application, HttpServerOptions options);

  /// Calls listen(2) again on the bound socket: httplib listens with a
  /// backlog of 5, and Linux applies a second listen's backlog. False when
  /// not bound or when listen fails.
  bool SetListenBacklog(int backlog);

  /// For handlers: close the connection after the current response (e.g.
  /// when the body was left unread, whose bytes must not be parsed as the
  /// next request). Applies to the calling connection thread only.
  static void CloseConnectionAfterResponse();

  /// The connection counters (for tests and metrics).
  const ConnectionLimiter& limiter() const { return limiter_; }

 private:
  class ConnectionStream;

  bool process_and_close_socket(socket_t sock) override;
  // Serves the connection's requests; true when it ends with an answer of
  // the guard's own (the client may still be sending).
  bool Serve(ConnectionStream& stream, ConnectionLane lane);
  // Writes `response` with Connection: close (its body not for HEAD),
  // each write within the write timeout.
  void Answer(ConnectionStream& stream, bool head_request, const HttpResponse& response);
  // Closes after draining what the client still sends, bounded.
  void LingeringClose(socket_t sock) const;

  HttpApplication& application_;
  const HttpServerOptions options_;
  RequestHeadLimits head_limits_;
  ConnectionLimiter limiter_;
};

}  // namespace drc::http
