#pragma once

// Counts the open HTTP connections per client address and in total, so that
// one client (or many slow ones) cannot take every connection of drcd. Plain
// bookkeeping, no socket: the transport asks Admit for each accepted
// connection and serves it according to the ticket's lane.

#include <cstddef>
#include <map>
#include <mutex>
#include <string>
#include <utility>

namespace drc::http {

/// The connection limits of an HttpServer.
struct ConnectionLimits {
  /// Connections served at once in total (each holds one thread).
  size_t max_connections = 256;
  /// Connections served at once from one client IP address.
  size_t max_connections_per_client = 32;
  /// Connections over a limit that are still read for one request at a
  /// time (to answer /healthz, /readyz, /metrics, or 503 otherwise); past
  /// this many, only a head that is there at once is answered.
  size_t max_over_limit_connections = 64;
};

/// How a connection is to be served.
enum class ConnectionLane {
  kServed,        ///< Within the limits: served in full (keep-alive).
  kOverLimit,     ///< One request, answered only if operational, then closed.
  kFlood,  ///< As kOverLimit, but only a head there at once is read.
};

/// Thread-safe counters of open connections.
class ConnectionLimiter {
 public:
  /// One admitted connection; releases its count when destroyed. Movable,
  /// not copyable; must not outlive the limiter.
  class Ticket {
   public:
    Ticket(Ticket&& other) noexcept;
    Ticket& operator=(Ticket&&) = delete;
    Ticket(const Ticket&) = delete;
    Ticket& operator=(const Ticket&) = delete;
    ~Ticket();

    /// How the connection is to be served.
    ConnectionLane lane() const { return lane_; }
    /// The client address the ticket counts against.
    const std::string& client_address() const { return client_address_; }

   private:
    friend class ConnectionLimiter;
    Ticket(ConnectionLimiter* limiter, std::string client_address, ConnectionLane lane)
        : limiter_(limiter), client_address_(std::move(client_address)), lane_(lane) {}
    ConnectionLimiter* limiter_;
    std::string client_address_;
    ConnectionLane lane_;
  };

  /// Limits of 0 are read as 1.
  explicit ConnectionLimiter(ConnectionLimits limits);

  /// Counts a new connection from `client_address` (an IP address without
  /// port; "" when unknown, which is then one client). kServed while both
  /// the client's and the total count are under their limits, else
  /// kOverLimit while fewer than max_over_limit_connections are, else
  /// kFlood.
  Ticket Admit(const std::string& client_address);

  /// Connections currently counted in the kServed lane.
  size_t served_connections() const;
  /// Connections currently counted in the kOverLimit lane.
  size_t over_limit_connections() const;

 private:
  void Release(const std::string& client_address, ConnectionLane lane);

  const ConnectionLimits limits_;
  mutable std::mutex mutex_;
  std::map<std::string, size_t> served_per_client_;
  size_t served_ = 0;
  size_t over_limit_ = 0;
};

}  // namespace drc::http
