#pragma once

// The cpp-httplib 0.11 binding of HttpApplication. httplib.h is included
// only by http_server.cc: it is a large header and defines macros and names
// (e.g. `_res`) that clash with Eigen when both reach one translation unit.

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "server/http/http_application.h"
#include "solvers/common/status.h"

namespace httplib {
class Server;
}  // namespace httplib

namespace drc::http {

/// Transport settings of an HttpServer.
struct HttpServerOptions {
  /// Connection-handling threads (httplib's ThreadPool). HTTP threads never
  /// solve, they wait for the worker pool, so a few more than the two
  /// solver workers keep health checks answering while solves queue up.
  size_t threads = 8;
  /// Limit on reading one request (header or body chunk), so a slow or
  /// silent client cannot hold a thread forever.
  std::chrono::seconds read_timeout{10};
  /// Limit on writing one response.
  std::chrono::seconds write_timeout{10};
  /// How long an idle keep-alive connection stays open.
  std::chrono::seconds keep_alive_timeout{5};
  /// Requests served on one connection before it is closed.
  size_t keep_alive_max_count = 100;
};

/// Serves an HttpApplication over HTTP/1.1 with cpp-httplib: every request
/// is one call into HttpApplication::Handle. TCP_NODELAY is on (without it
/// small responses stall ~40-90 ms on delayed ACKs). Bodies over the
/// application's max_body_bytes get the contract's 413 problem: httplib
/// 0.11 compares Content-Length with its payload limit before reading the
/// body, then discards (without buffering) the body and sets status 413,
/// which the error handler turns into the problem+json.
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
  /// loopback), kUnavailable when binding fails (address in use, bad host),
  /// kAborted when already started.
  StatusOr<int> Start(const std::string& host, int port);

  /// Stops accepting, lets in-flight requests finish, closes keep-alive
  /// connections and joins the threads. Idempotent; safe before Start.
  void Stop();

  /// The bound port, or 0 when not started.
  int port() const { return port_; }

 private:
  HttpApplication& application_;
  HttpServerOptions options_;
  std::unique_ptr<httplib::Server> server_;
  std::thread listener_;
  std::mutex lifecycle_mutex_;
  int port_ = 0;
};

}  // namespace drc::http
