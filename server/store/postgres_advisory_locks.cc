#include "server/store/postgres_advisory_locks.h"

#include <algorithm>
#include <exception>
#include <utility>

namespace drc::store {
namespace {

// How often a lease held by another replica is tried again: first after
// 1 ms, then twice as long each time up to 16 ms, so a step waits at most
// that much longer than the replica stepping the controller.
constexpr std::chrono::microseconds kLeaseRetry{1000};
constexpr std::chrono::microseconds kLeaseRetryLongest{16000};

}  // namespace

std::uint64_t StableHash(const std::string& text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (unsigned char byte : text) {
    hash ^= byte;
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

std::int64_t LeaseLockKey(const std::string& id) { return static_cast<std::int64_t>(StableHash(id)); }

std::int32_t TwoKeyLockKey(const std::string& text) {
  const std::uint64_t hash = StableHash(text);
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(hash ^ (hash >> 32)));
}

/// A held lease: the id in the in-process set and the advisory lock on the
/// session that took it.
class PostgresAdvisoryLocks::HeldLease final : public ControllerLease {
 public:
  HeldLease(std::shared_ptr<PostgresAdvisoryLocks> locks, std::string id, std::uint64_t session_number)
      : locks_(std::move(locks)), id_(std::move(id)), session_number_(session_number) {}
  ~HeldLease() override { locks_->Release(id_, session_number_); }
  HeldLease(const HeldLease&) = delete;
  HeldLease& operator=(const HeldLease&) = delete;

 private:
  const std::shared_ptr<PostgresAdvisoryLocks> locks_;
  const std::string id_;
  const std::uint64_t session_number_;
};

std::shared_ptr<PostgresAdvisoryLocks> PostgresAdvisoryLocks::Create(PostgresSettings settings) {
  return std::shared_ptr<PostgresAdvisoryLocks>(new PostgresAdvisoryLocks(std::move(settings)));
}

void PostgresAdvisoryLocks::DropSessionLocked() {
  session_.reset();
  answering_.clear();
}

StatusOr<PgResult> PostgresAdvisoryLocks::ExecLocked(const char* sql, std::initializer_list<PgParam> params) {
  for (int attempt = 0;; ++attempt) {
    if (session_ != nullptr && session_->broken()) DropSessionLocked();
    if (session_ == nullptr) {
      StatusOr<std::unique_ptr<PostgresConnection>> connected = PostgresConnection::Connect(settings_);
      if (!connected.ok()) return connected.status();
      session_ = std::move(*connected);
      ++session_number_;
    }
    StatusOr<PgResult> result = session_->Exec(sql, params);
    // A session that broke since its last use (a server restart) fails its
    // first statement; a new session is what the caller needs, once.
    if (result.ok() || !session_->broken() || attempt > 0) return result;
  }
}

StatusOr<std::unique_ptr<ControllerLease>> PostgresAdvisoryLocks::Lease(
    const std::string& id, std::chrono::steady_clock::time_point deadline) {
  const std::int64_t key = LeaseLockKey(id);
  std::unique_lock<std::mutex> lock(mutex_);
  // Each try is a round trip on the one lock session that every lease and
  // answering check of this process shares: the wait between tries grows,
  // so that steps waiting for another replica do not crowd it.
  std::chrono::microseconds retry = kLeaseRetry;
  while (true) {
    if (closed_) return Status(StatusCode::kUnavailable, "the store is closed");
    if (leased_.count(id) == 0) {
      StatusOr<PgResult> tried = ExecLocked("SELECT pg_try_advisory_lock($1)", {PgParam::Int64(key)});
      if (!tried.ok()) {
        return Status(tried.status().code(), "lease of controller " + id + ": " + tried.status().message());
      }
      StatusOr<bool> taken = tried->Bool(0, 0);
      if (!taken.ok()) return taken.status();
      if (*taken) {
        try {
          leased_.insert(id);
          return std::unique_ptr<ControllerLease>(new HeldLease(shared_from_this(), id, session_number_));
        } catch (...) {
          // Out of memory with the lock taken: give it back before failing.
          leased_.erase(id);
          UnlockOrDropLocked(key);
          throw;
        }
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      return Status(StatusCode::kUnavailable,
                    "controller " + id + " was being stepped by another request until the deadline passed");
    }
    // Waiting releases the mutex; a lease ended in-process wakes it at once.
    released_.wait_until(lock, std::min(deadline, now + retry));
    retry = std::min<std::chrono::microseconds>(retry * 2, kLeaseRetryLongest);
  }
}

void PostgresAdvisoryLocks::Release(const std::string& id, std::uint64_t session_number) noexcept {
  std::lock_guard<std::mutex> guard(mutex_);
  leased_.erase(id);
  if (session_ != nullptr && session_number == session_number_ && !closed_) UnlockOrDropLocked(LeaseLockKey(id));
  released_.notify_all();
}

void PostgresAdvisoryLocks::UnlockOrDropLocked(std::int64_t key) noexcept {
  bool unlocked = false;
  try {
    unlocked = session_->Run("SELECT pg_advisory_unlock($1)", {PgParam::Int64(key)}).ok();
  } catch (const std::exception&) {
    unlocked = false;
  }
  // A lock that could not be released must not stay held: closing the
  // session releases it (and the others, which their holders keep
  // believing in until they end; store.h).
  if (!unlocked) DropSessionLocked();
}

StatusOr<bool> PostgresAdvisoryLocks::ClaimAnswering(const std::string& id) {
  // A lock per bucket of ids, not per id: the server's lock table is
  // shared with every other lock and fixed in size, and any DDS peer may
  // send any number of ids. The holder of a bucket answers all its ids and
  // nobody else does, which is all the claim has to promise.
  const std::int32_t bucket = static_cast<std::int32_t>(
      static_cast<std::uint32_t>(TwoKeyLockKey(id)) % static_cast<std::uint32_t>(kAnsweringBuckets));
  std::lock_guard<std::mutex> guard(mutex_);
  if (closed_) return Status(StatusCode::kUnavailable, "the store is closed");
  if (answering_.count(bucket) > 0) {
    // Held on this session if the session still lives: one round trip
    // tells (a restarted server has forgotten every lock).
    StatusOr<PgResult> alive = ExecLocked("SELECT 1", {});
    if (!alive.ok()) return alive.status();
    if (answering_.count(bucket) > 0) return true;
  }
  StatusOr<PgResult> tried = ExecLocked("SELECT pg_try_advisory_lock($1, $2)",
                                        {PgParam::Int32(kAnsweringLockSpace), PgParam::Int32(bucket)});
  if (!tried.ok()) return tried.status();
  StatusOr<bool> taken = tried->Bool(0, 0);
  if (!taken.ok()) return taken.status();
  if (*taken) answering_.insert(bucket);
  return *taken;
}

void PostgresAdvisoryLocks::Close() noexcept {
  std::lock_guard<std::mutex> guard(mutex_);
  closed_ = true;
  // The server releases a closed session's locks once its backend notices
  // the end, a moment after the close; releasing them first makes the next
  // replica's claim succeed as soon as this returns.
  if (session_ != nullptr && !session_->broken()) {
    try {
      (void)session_->Run("SELECT pg_advisory_unlock_all()");
    } catch (...) {
      // Out of memory: the close below releases them a moment later.
    }
  }
  session_.reset();
  answering_.clear();
  released_.notify_all();
}

}  // namespace drc::store
