#pragma once

// The SQLite backend of the store (store.h): controllers and experiments in
// one SQLite database (WAL) under the data dir, for one drcd (drcd.lock
// keeps a second process out, so leases and run claims only order this
// process's threads).
//
// Durability contract: every method that writes returns only after its
// transaction is committed, so the daemon may send a step's answer as soon
// as UpdateControllerState returns ok. What a commit survives is
// StoreOptions::durability: with Durability::kPower (the default) the WAL
// is fsync'd at every commit (synchronous=FULL), and after kill -9, power
// loss or a kernel panic a reopened store holds every write that returned
// ok, and possibly none of the one in flight. With Durability::kProcess
// (synchronous=NORMAL) a commit is in the WAL in the page cache: it survives
// kill -9 of any process, but the last commits may vanish with the machine
// (power loss, kernel panic).
//
// Ownership: `owner` is an opaque key chosen by the daemon (a hash of the
// bearer token, never the token itself; any string, empty included, e.g. the
// anonymous loopback user). Methods that take an owner treat an object of
// another owner exactly like a missing one (same kNotFound, same message),
// so an id never reveals that it exists. Methods without an owner are for
// the daemon's own machinery (resuming and running experiments), which has
// already checked the owner when the work was accepted.
//
// Threads: a Store may be shared by any number of threads; one mutex
// serializes all calls on its single connection (SQLite has one writer per
// file anyway). With Durability::kPower a commit costs 0.2-4 ms here,
// nearly all of it the WAL fsync; with kProcess 20-50 us.
//
// Group commit: concurrent UpdateControllerState calls share commits. A
// call that finds other calls waiting for the store leaves its write in
// the open transaction and waits; the last of a run of waiting calls (or
// the kLargestCommitGroup-th) commits them all with one fsync, and each
// returns once that commit is done: its write is as durable as if it had
// committed alone, and a failed commit fails every call of the group (none
// of their writes is stored). A call alone commits at once, so grouping
// adds no latency without concurrency. Every other method first commits
// an open group, so it never sees, nor rolls back, a write not yet
// acknowledged.
//
// Errors: no exception leaves a method. kInvalidArgument (with a JSON
// pointer into the argument) for values the store refuses; kNotFound for
// missing ids; kQuotaExceeded for an owner over a quota the caller passed;
// kInsufficientStorage for a full disk (or a database at its size limit),
// after which nothing of the failed write is stored and the store keeps
// serving reads, and serves writes again once there is room; kUnavailable
// for a data dir locked by another store, no memory, or another I/O error;
// kInternal for a corrupt file and for a broken serialization contract (see
// UpdateControllerState). Messages name the data dir or file when the
// failure is about them.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/store/store.h"

namespace drc::store {

class SqliteDatabase;
struct PreparedStatements;
class DataDirLock;

/// The SQLite store. Create with Open; destroy to close (the destructor
/// flushes nothing that was not already durable, so kill -9 loses nothing
/// either).
class SqliteStore final : public Store {
 public:
  /// File name of the database inside the data dir (with SQLite's -wal and
  /// -shm files beside it, and drcd.lock).
  static constexpr const char* kDatabaseFileName = "drcd.sqlite3";

  /// Opens the store in `data_dir`, creating the directory (and parents)
  /// and the database if missing, and migrating an older schema. Fails with
  /// a Status naming the path when the directory cannot be created or
  /// written, when the file is not a SQLite database or not a drcd store,
  /// when its schema is newer than this build, or (kUnavailable) when
  /// another Store holds the data dir.
  static StatusOr<std::unique_ptr<SqliteStore>> Open(const std::string& data_dir, const StoreOptions& options = {});

  /// The most state writes one commit carries (group commit; failed ones
  /// count too): bounds how long the first of a group waits behind the
  /// others.
  static constexpr int kLargestCommitGroup = 64;

  /// Closes the connection (checkpointing the WAL) and releases the data
  /// dir lock. Must not run while another thread is inside a method.
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  /// The data dir given to Open.
  const std::string& data_dir() const { return data_dir_; }
  const std::string& location() const override { return data_dir_; }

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
  /// One process holds the data dir, so the lease is this process's own:
  /// a mutex per controller id, waited for until `deadline`.
  StatusOr<std::unique_ptr<ControllerLease>> LeaseController(const std::string& id,
                                                             std::chrono::steady_clock::time_point deadline) override;
  /// Always true: no other process answers from this data dir.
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
  /// Claims are kept in memory (this process is the only one): a run is
  /// claimable when it is not recorded and no live claim holds it.
  StatusOr<std::unique_ptr<ExperimentRunClaim>> ClaimExperimentRun() override;
  StatusOr<std::vector<ExperimentRecord>> InterruptedExperiments() override;
  CommitCounts commit_counts() override;

 private:
  SqliteStore(std::string data_dir, std::unique_ptr<DataDirLock> lock, std::unique_ptr<SqliteDatabase> db,
        std::unique_ptr<PreparedStatements> statements);

  // Runs `body` under the mutex, after committing an open commit group,
  // turning any escaping exception into a Status, so that no public method
  // throws.
  template <typename Body>
  auto Locked(Body&& body) -> decltype(body());

  // The writes of one group commit (see the file comment).
  struct CommitGroup {
    int joined = 0;       // writers that joined it, their writes failed or not
    int writes = 0;       // written and waiting for the commit
    bool ended = false;   // committed or rolled back
    Status status;        // the commit's, once ended
  };
  // Commits (or, failing, rolls back) the open group and wakes its
  // writers. Under the mutex.
  void EndGroupLocked();

  // Group commit: the open group (null when no transaction is open), the
  // writers waiting for the mutex, and where a group's writers wait.
  std::shared_ptr<CommitGroup> group_;
  std::atomic<int> writers_arriving_{0};
  std::condition_variable group_ended_;
  std::uint64_t group_commits_ = 0;
  std::uint64_t grouped_writes_ = 0;

  StatusOr<ExperimentRecord> ExperimentById(const std::string& id);
  StatusOr<ExperimentRecord> FinishLocked(const std::string& id, ExperimentStatus status,
                                          const std::string& result_json, const std::string& error);

  class RunClaim;
  // Gives back a claim that ends without a record (RunClaim's destructor).
  void ReleaseClaim(const std::string& id, std::int64_t run_index);

  // Where ClaimExperimentRun stands in one live experiment: every run below
  // `next` is recorded, claimed, or in `returned` (claims given back).
  // Guarded by mutex_; entries of experiments no longer live are dropped.
  struct ClaimCursor {
    std::int64_t next = 0;
    std::set<std::int64_t> returned;
  };
  std::map<std::string, ClaimCursor> claim_cursors_;

  // The mutexes of LeaseController, by controller id (entries of
  // controllers nobody leases are dropped).
  class Lease;
  std::mutex leases_mutex_;
  std::map<std::string, std::weak_ptr<std::timed_mutex>> lease_mutexes_;

  std::string data_dir_;
  std::mutex mutex_;
  // Destroyed in reverse order: statements before the connection, the
  // connection before the lock that keeps other processes out.
  std::unique_ptr<DataDirLock> lock_;
  std::unique_ptr<SqliteDatabase> db_;
  std::unique_ptr<PreparedStatements> statements_;
};

}  // namespace drc::store
