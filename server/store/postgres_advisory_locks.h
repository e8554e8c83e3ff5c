#pragma once

// The advisory locks of one PostgresStore: the controller leases and the
// answering claims, all held by one dedicated session (the lock session),
// so that the server releases every one of them when this process's
// session ends, kill -9 included. Not part of the store's contract: only
// server/store/postgres_*.cc include it.
//
// An advisory lock is reentrant within its session, so it cannot order
// this process's own threads: a lease is also entered in a set of the ids
// leased here, and a second lease of one id waits for the first in-process
// as it waits for another replica.
//
// When the lock session breaks (a server restart), every lock it held is
// gone: the set of answering claims is cleared and a new session is
// connected on the next call, which claims anew, so that no two replicas
// both believe they answer. Leases held at that moment cannot be told
// (store.h: the revision compare-and-swap is the last line of defence);
// they end as usual, without an unlock on the new session.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "common/status.h"
#include "server/store/postgres_connection.h"
#include "server/store/store.h"

namespace drc::store {

/// The key spaces of the two-key advisory locks, `pg_advisory_lock(int4,
/// int4)`, whose keys never collide with the one-key (bigint) leases.
/// "drc" and a serial, so that another application's locks on the same
/// database are unlikely to collide either.
inline constexpr std::int32_t kSchemaLockSpace = 0x64726300;
inline constexpr std::int32_t kAnsweringLockSpace = 0x64726301;

/// The answering claims' buckets of ids (ClaimAnswering): at most this many
/// advisory locks per replica, whatever the number of ids.
inline constexpr std::int32_t kAnsweringBuckets = 1024;
inline constexpr std::int32_t kControllerQuotaLockSpace = 0x64726302;
inline constexpr std::int32_t kRunQuotaLockSpace = 0x64726303;

/// A 64-bit FNV-1a hash of `text`: the same on every replica and every
/// build (std::hash is neither), since the replicas' lock keys must agree.
std::uint64_t StableHash(const std::string& text);

/// The one-key advisory lock of controller `id`'s lease.
std::int64_t LeaseLockKey(const std::string& id);

/// The second key of a two-key advisory lock on `text` (an id, an owner).
std::int32_t TwoKeyLockKey(const std::string& text);

/// The lock session and what it holds. Thread-safe; owned by shared_ptr
/// (leases keep it alive, so a lease may outlive its store).
class PostgresAdvisoryLocks : public std::enable_shared_from_this<PostgresAdvisoryLocks> {
 public:
  /// Locks whose session is made with `settings` (connected on first use).
  static std::shared_ptr<PostgresAdvisoryLocks> Create(PostgresSettings settings);

  /// Store::LeaseController: the lease of controller `id`, tried every
  /// millisecond until `deadline`; kUnavailable naming the controller when
  /// the deadline passes first or the server cannot be reached.
  StatusOr<std::unique_ptr<ControllerLease>> Lease(const std::string& id,
                                                   std::chrono::steady_clock::time_point deadline);

  /// Store::ClaimAnswering: true while this process holds (or now takes)
  /// the answering lock of `id`, verified on the server at every call.
  StatusOr<bool> ClaimAnswering(const std::string& id);

  /// Releases every lock and closes the lock session, then refuses
  /// further leases and claims with kUnavailable. Leases still alive end
  /// without a round trip.
  void Close() noexcept;

 private:
  class HeldLease;
  explicit PostgresAdvisoryLocks(PostgresSettings settings) : settings_(std::move(settings)) {}

  // Runs `sql` on the lock session, connecting one when there is none; a
  // session found broken is replaced (its locks are gone, the answering
  // claims forgotten) and `sql` tried once more on the new one. Under mutex_.
  StatusOr<PgResult> ExecLocked(const char* sql, std::initializer_list<PgParam> params);
  // Forgets the session and everything it held. Under mutex_.
  void DropSessionLocked();
  // Releases the lease lock `key` on session_, or closes the session when
  // that fails. Under mutex_, with a session.
  void UnlockOrDropLocked(std::int64_t key) noexcept;
  // Ends a lease (HeldLease's destructor): unlocks it when its session is
  // still the one that took it, and wakes the leases waiting in-process.
  void Release(const std::string& id, std::uint64_t session_number) noexcept;

  const PostgresSettings settings_;
  std::mutex mutex_;
  std::condition_variable released_;
  std::unique_ptr<PostgresConnection> session_;
  std::uint64_t session_number_ = 0;  // incremented at every new session
  std::set<std::string> leased_;      // ids leased by this process
  std::set<std::int32_t> answering_;  // id buckets this process answers (on session_)
  bool closed_ = false;
};

}  // namespace drc::store
