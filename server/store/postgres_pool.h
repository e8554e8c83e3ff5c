#pragma once

// The connection pool of PostgresStore: at most a fixed number of
// sessions, opened on demand and kept idle for the next call; a call waits
// a bounded time for a free one. A session that broke (a server restart, a
// network failure) is closed instead of being kept, and so are the idle
// ones beside it, which the same restart broke too: the next calls connect
// anew instead of failing one by one on dead sessions. Not part of the
// store's contract: only server/store/postgres_*.cc include it.

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <vector>

#include "common/status.h"
#include "server/store/postgres_connection.h"

namespace drc::store {

class PostgresPool;

/// One session taken from the pool, given back when destroyed (or closed
/// when it broke or was left inside a transaction that cannot be rolled
/// back). Movable; keeps the pool alive.
class PooledConnection {
 public:
  PooledConnection(std::shared_ptr<PostgresPool> pool, std::unique_ptr<PostgresConnection> connection);
  PooledConnection(PooledConnection&&) noexcept = default;
  PooledConnection& operator=(PooledConnection&&) = delete;
  PooledConnection(const PooledConnection&) = delete;
  PooledConnection& operator=(const PooledConnection&) = delete;
  ~PooledConnection();

  PostgresConnection& operator*() const { return *connection_; }
  PostgresConnection* operator->() const { return connection_.get(); }

 private:
  std::shared_ptr<PostgresPool> pool_;
  std::unique_ptr<PostgresConnection> connection_;
};

/// The pool. Thread-safe; owned by shared_ptr (connections out of it keep
/// it alive).
class PostgresPool : public std::enable_shared_from_this<PostgresPool> {
 public:
  /// A pool of at most `max_connections` (>= 1) sessions made with
  /// `settings`; a call waits for a free one at most `wait`.
  static std::shared_ptr<PostgresPool> Create(PostgresSettings settings, int max_connections,
                                              std::chrono::milliseconds wait);

  /// An idle session, or a new one when fewer than max_connections are
  /// open, else the first given back within `wait`; kUnavailable naming
  /// the server when none is free in time or it cannot be reached.
  StatusOr<PooledConnection> Acquire();

  /// A new session outside the pool's count (the advisory lock session).
  StatusOr<std::unique_ptr<PostgresConnection>> ConnectUnpooled() const;

  const PostgresSettings& settings() const { return settings_; }

 private:
  friend class PooledConnection;
  PostgresPool(PostgresSettings settings, int max_connections, std::chrono::milliseconds wait)
      : settings_(std::move(settings)), max_connections_(max_connections), wait_(wait) {}
  // Takes a session back from a PooledConnection.
  void GiveBack(std::unique_ptr<PostgresConnection> connection) noexcept;

  const PostgresSettings settings_;
  const int max_connections_;
  const std::chrono::milliseconds wait_;
  std::mutex mutex_;
  std::condition_variable freed_;
  std::vector<std::unique_ptr<PostgresConnection>> idle_;
  int open_ = 0;  // idle plus taken plus being connected
};

}  // namespace drc::store
