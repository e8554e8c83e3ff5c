#include "server/store/postgres_pool.h"

#include <utility>

namespace drc::store {

PooledConnection::PooledConnection(std::shared_ptr<PostgresPool> pool, std::unique_ptr<PostgresConnection> connection)
    : pool_(std::move(pool)), connection_(std::move(connection)) {}

PooledConnection::~PooledConnection() {
  if (pool_ != nullptr && connection_ != nullptr) pool_->GiveBack(std::move(connection_));
}

std::shared_ptr<PostgresPool> PostgresPool::Create(PostgresSettings settings, int max_connections,
                                                   std::chrono::milliseconds wait) {
  std::shared_ptr<PostgresPool> pool(new PostgresPool(std::move(settings), max_connections, wait));
  // GiveBack runs in destructors: its push_back must never allocate.
  pool->idle_.reserve(static_cast<std::size_t>(max_connections));
  return pool;
}

StatusOr<std::unique_ptr<PostgresConnection>> PostgresPool::ConnectUnpooled() const {
  return PostgresConnection::Connect(settings_);
}

StatusOr<PooledConnection> PostgresPool::Acquire() {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline = std::chrono::steady_clock::now() + wait_;
  while (idle_.empty() && open_ >= max_connections_) {
    if (freed_.wait_until(lock, deadline) == std::cv_status::timeout && idle_.empty() && open_ >= max_connections_) {
      return Status(StatusCode::kUnavailable, "all " + std::to_string(max_connections_) + " connections to " +
                                                  settings_.server + " stayed busy for " +
                                                  std::to_string(wait_.count()) + " ms");
    }
  }
  if (!idle_.empty()) {
    std::unique_ptr<PostgresConnection> connection = std::move(idle_.back());
    idle_.pop_back();
    return PooledConnection(shared_from_this(), std::move(connection));
  }
  ++open_;
  lock.unlock();
  // Connecting takes a round trip or several (up to connect_timeout): not
  // under the mutex, so that other calls go on with idle sessions.
  StatusOr<std::unique_ptr<PostgresConnection>> connected = PostgresConnection::Connect(settings_);
  if (!connected.ok()) {
    lock.lock();
    --open_;
    freed_.notify_one();
    return connected.status();
  }
  return PooledConnection(shared_from_this(), std::move(*connected));
}

void PostgresPool::GiveBack(std::unique_ptr<PostgresConnection> connection) noexcept {
  // A transaction left open (a failure between BEGIN and COMMIT, a claim
  // given back) is rolled back here, so the next user starts clean; if even
  // that fails (or throws: this runs in destructors) the session is closed.
  if (!connection->broken() && connection->in_transaction()) {
    try {
      (void)connection->Run("ROLLBACK");
    } catch (...) {
      connection.reset();
    }
  }
  std::lock_guard<std::mutex> guard(mutex_);
  if (connection == nullptr || connection->broken() || connection->in_transaction()) {
    // The idle sessions beside it most likely broke with it. Closed under
    // the mutex (PQfinish writes one message and closes the socket): no
    // allocation, nothing to throw.
    open_ -= 1 + static_cast<int>(idle_.size());
    idle_.clear();
    connection.reset();
  } else {
    idle_.push_back(std::move(connection));  // within the capacity reserved by Create
  }
  freed_.notify_all();
}

}  // namespace drc::store
