#pragma once

// The PostgreSQL backend of the store (store.h): controllers and
// experiments in one PostgreSQL database that any number of drcd replicas
// share (libpq, Debian's libpq-dev).
//
// Schema: migrated to this build's version at Open, under an advisory lock,
// so replicas starting together migrate once; a database whose schema is
// newer than this build is refused, and so is one with a controllers table
// but no drcd schema_version (another application's). Text is stored
// byte-for-byte, so the database must be UTF8 (or SQL_ASCII): the sessions
// set client_encoding UTF8, and the server refuses text that is not UTF-8
// or holds a NUL byte (kInvalidArgument, where SqliteStore stores any
// bytes). Doubles are bytea of 8 bytes each, as double_blob.h writes them.
//
// Durability contract: a method that writes returns after its transaction
// is committed. With Durability::kPower the sessions keep the server's
// synchronous_commit (on by default: the commit is flushed to the server's
// WAL, and to its synchronous standbys if it has any); with kProcess they
// set synchronous_commit = off (a commit survives a crash of any drcd, not
// one of the server's machine).
//
// Connections: a pool of at most StoreOptions::max_connections, opened on
// demand; a call waits for a free one at most statement_timeout (then
// kUnavailable). Every session has the store's statement_timeout and
// application_name drcd (unless the URL names another). One of them, the
// lock session, holds every advisory lock of this process (the controller
// leases and answering claims); a claimed experiment run holds one pooled
// connection with its open transaction until Record or release. A
// connection that breaks (a server restart, a network failure) is dropped,
// with the idle ones beside it, and the call fails with kUnavailable; the
// next call connects anew, so the store recovers by itself once the server
// is back. TCP keepalives (idle 5 s, 2 probes 2 s apart), set on both ends
// (libpq's, and the server's tcp_keepalives_* and tcp_user_timeout of each
// session), find a dead server or replica within about ten seconds when no
// packet says so earlier.
//
// Leases: LeaseController is a session advisory lock on a 64-bit hash of
// the controller's id, tried after 1 ms, then twice as long each time up to
// 16 ms, until the deadline (so a step waits for the replica stepping the
// controller, and little longer); such
// a lock is reentrant within its session, so an in-process set of the ids
// leased orders this process's own threads. ClaimAnswering is a session
// advisory lock of another key space on one of kAnsweringBuckets buckets
// of ids (the server's lock table is small and shared), kept until this process's lock
// session ends and verified by a round trip at every call (after a server
// restart, the first replica to ask takes over). PostgreSQL releases both
// when a replica's session ends, kill -9 included (its socket closes), so a
// dead replica's controllers pass to a live one at once, or after the
// keepalive time when its machine vanished. Leases and claims may outlive
// their store (they keep what they need alive); destroying the store ends
// its lock session at once.
//
// Run claims: ClaimExperimentRun locks one not yet recorded run row with
// SELECT ... FOR UPDATE SKIP LOCKED in a transaction that Record commits;
// a replica that dies mid-run aborts that transaction with its session, so
// another replica claims the run again and only that run's work is lost.
//
// Errors as store.h, from the server's SQLSTATE: connection failures, a
// server shutting down or starting (57P01..57P03), statement and lock
// timeouts, serialization failures and deadlocks, and too many connections
// are kUnavailable (the daemon answers 503 with Retry-After); disk full
// (53100) is kInsufficientStorage; text the server refuses (see Schema) is
// kInvalidArgument; anything else unexpected (a unique violation on a
// random id among them) is kInternal.
// Messages name the server (host, port, database), never the password.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/store/store.h"

namespace drc::store {

class PostgresAdvisoryLocks;
class PostgresPool;

/// The PostgreSQL store. Create with Open; thread-safe.
class PostgresStore final : public Store {
 public:
  /// Connects to the database at `url` (a libpq connection URI,
  /// "postgresql://user:password@host:port/database?..."), migrates its
  /// schema and returns the store. kInvalidArgument for a malformed URL or
  /// options (StoreOptions::max_database_bytes must be 0: the server limits
  /// its own size; max_connections must be >= 2); kUnavailable when the
  /// server cannot be reached or refuses the login; kInternal when the
  /// database holds a newer drcd schema or tables of another application.
  static StatusOr<std::unique_ptr<PostgresStore>> Open(const std::string& url, const StoreOptions& options = {});

  ~PostgresStore() override;
  PostgresStore(const PostgresStore&) = delete;
  PostgresStore& operator=(const PostgresStore&) = delete;

  /// The URL without its password.
  const std::string& location() const override { return location_; }

  // The Store interface (store.h has the contracts).
  StatusOr<ControllerRecord> CreateController(const ControllerRecord& draft,
                                              std::int64_t max_controllers_of_owner = 0) override;
  StatusOr<std::int64_t> CountControllers(const std::string& owner) override;
  StatusOr<ControllerRecord> GetController(const std::string& id, const std::string& owner) override;
  StatusOr<ControllerStateRecord> GetControllerState(const std::string& id, const std::string& owner) override;
  StatusOr<std::string> ControllerOwner(const std::string& id) override;
  StatusOr<std::vector<ControllerSummary>> ListControllers(const std::string& owner) override;
  StatusOr<std::int64_t> CountAllControllers() override;
  StatusOr<std::int64_t> UpdateControllerState(const std::string& id, const std::string& owner,
                                               std::int64_t expected_revision, const ControllerStateRecord& new_state,
                                               const StoredAnswer* answer = nullptr) override;
  StatusOr<std::optional<StoredAnswer>> FindAnswer(const std::string& id, const std::string& owner,
                                                   const std::string& key) override;
  Status DeleteController(const std::string& id, const std::string& owner) override;
  StatusOr<std::unique_ptr<ControllerLease>> LeaseController(const std::string& id,
                                                             std::chrono::steady_clock::time_point deadline) override;
  StatusOr<bool> ClaimAnswering(const std::string& id) override;

  StatusOr<ExperimentRecord> CreateExperiment(const std::string& owner, const std::string& spec_json,
                                              std::int64_t runs_total,
                                              std::int64_t max_queued_runs_of_owner = 0) override;
  StatusOr<std::int64_t> QueuedExperimentRuns(const std::string& owner) override;
  StatusOr<ExperimentRecord> GetExperiment(const std::string& id, const std::string& owner) override;
  StatusOr<std::vector<ExperimentRecord>> ListExperiments(const std::string& owner) override;
  StatusOr<ExperimentRecord> UpdateExperimentProgress(const std::string& id,
                                                      const std::string& partial_result_json) override;
  StatusOr<ExperimentRecord> AppendExperimentRun(const std::string& id, std::int64_t run_index,
                                                 const std::string& run_json) override;
  StatusOr<std::vector<ExperimentRunRecord>> ExperimentRuns(const std::string& id) override;
  StatusOr<ExperimentRecord> FinishExperiment(const std::string& id, ExperimentStatus status,
                                              const std::string& result_json, const std::string& error) override;
  StatusOr<ExperimentRecord> CancelExperiment(const std::string& id, const std::string& owner) override;
  StatusOr<std::unique_ptr<ExperimentRunClaim>> ClaimExperimentRun() override;
  StatusOr<std::vector<ExperimentRecord>> InterruptedExperiments() override;
  /// Every state write is its own commit (no group commit).
  CommitCounts commit_counts() override;

 private:
  class RunClaim;
  PostgresStore(std::string location, std::shared_ptr<PostgresPool> pool,
                std::shared_ptr<PostgresAdvisoryLocks> locks);

  // Ends experiment `id` (of `owner` when not null) with `status` unless
  // it is terminal already; the record after the call.
  StatusOr<ExperimentRecord> EndExperiment(const std::string& id, const std::string* owner, ExperimentStatus status,
                                           const std::string* result_json, const std::string& error);

  std::string location_;
  // Shared with the claims and leases out of this store, which may
  // outlive it (postgres_pool.h, postgres_advisory_locks.h).
  std::shared_ptr<PostgresPool> pool_;
  std::shared_ptr<PostgresAdvisoryLocks> locks_;
  // UpdateControllerState calls that returned ok (each its own commit).
  std::atomic<std::uint64_t> state_writes_{0};
};

}  // namespace drc::store
