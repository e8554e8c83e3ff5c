#pragma once

// The cpp-httplib 0.11 binding of HttpApplication. httplib.h is included
// only by the transport's .cc files (and guarded_server.h, which only they
// include): it is a large header and defines macros and names (e.g. `_res`)
// that clash with Eigen when both reach one translation unit.

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "server/http/http_application.h"
#include "common/status.h"

namespace drc::http {

class GuardedServer;

/// Transport settings of an HttpServer.
struct HttpServerOptions {
  /// Connection threads kept while idle. More are started on demand (one
  /// per open connection, up to the connection limits), so a connection
  /// never waits behind a slow one; the extra ones end when idle.
  size_t threads = 8;
  /// Connections served at once in total (--max-connections).
  size_t max_connections = 256;
  /// Connections served at once from one client IP address
  /// (--max-connections-per-client).
  size_t max_connections_per_client = 32;
  /// Connections over a limit read at once for their one request (only
  /// /healthz, /readyz and /metrics are answered, others get 503); more
  /// are answered only when their head is there at once (20 ms), else 503.
  size_t max_over_limit_connections = 64;
  /// Pending connections the kernel queues before accept (listen(2)).
  int listen_backlog = 1024;
  /// Reading one request head in total (a slow client is disconnected).
  std::chrono::milliseconds head_timeout{10000};
  /// The same for a connection over its limit.
  std::chrono::milliseconds over_limit_head_timeout{1000};
  /// The same past the over-limit lane: only a head that is there almost
  /// at once is answered.
  std::chrono::milliseconds flood_head_timeout{20};
  /// Reading one request body in total.
  std::chrono::milliseconds body_timeout{60000};
  /// One wait for body bytes.
  std::chrono::seconds read_timeout{10};
  /// Limit on writing one response.
  std::chrono::seconds write_timeout{10};
  /// How long an idle keep-alive connection stays open.
  std::chrono::seconds keep_alive_timeout{5};
  /// Requests served on one connection before it is closed.
  size_t keep_alive_max_count = 100;
  /// Retry-After seconds of the 503 to a connection over a limit.
  int retry_after_seconds = 1;
};

/// Serves an HttpApplication over HTTP/1.1 with cpp-httplib: every request
/// is one call into HttpApplication::Handle. TCP_NODELAY is on (without it
/// small responses stall ~40-90 ms on delayed ACKs). Each connection first
/// passes GuardedServer (guarded_server.h): connection limits, a total
/// deadline on the request head, refusal of request-smuggling shapes, and a
/// declared Content-Length over the application's max_body_bytes answered
/// 413 at once; a chunked body is cut off at the limit while streaming. The
/// port is bound without SO_REUSEPORT, so a port another process listens
/// on is refused instead of shared.
///
/// Thread-safety: Start and Stop are for one controlling thread; Handle
/// runs on httplib's threads.
class HttpServer {
 public:
  /// `application` must outlive the server.
  explicit HttpServer(HttpApplication& application, HttpServerOptions options = {});
  /// Stops the server (see Stop).
  ~HttpServer();

  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds `host:port` (port 0: an ephemeral port) and serves on a
  /// background thread. Returns the bound port. Fails with kInvalidArgument
  /// when CheckListenAddressAllowed refuses the host (no tokens and not
  /// loopback), kUnavailable when binding fails (address in use, also by
  /// another process; bad host), kAborted when already started.
  StatusOr<int> Start(const std::string& host, int port);

  /// Stops accepting, lets in-flight requests finish, closes keep-alive
  /// connections and joins the threads. Idempotent; safe before Start.
  void Stop();

  /// The bound port, or 0 when not started.
  int port() const { return port_; }

 private:
  HttpApplication& application_;
  HttpServerOptions options_;
  std::unique_ptr<GuardedServer> server_;
  std::thread listener_;
  std::mutex lifecycle_mutex_;
  int port_ = 0;
};

}  // namespace drc::http
