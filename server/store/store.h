#pragma once

// The persistent store of drcd: controllers and experiments in one SQLite
// database (WAL) under the data dir. Transport-free: the daemon's registry
// and experiment runner call it; HTTP and DDS never see it.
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
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "server/store/durability.h"

namespace drc::store {

/// The part of a controller that every step rewrites.
struct ControllerStateRecord {
  /// The time index k of the next step (0 after create or reset).
  std::int64_t step = 0;
  /// The nominal state z_k, length n. Finite values only.
  std::vector<double> nominal;
  /// False before the first step and after a reset: there is no plan to
  /// warm-start from. An empty `plan` with has_plan = true is a valid plan of
  /// length zero; a non-empty plan with has_plan = false is refused.
  bool has_plan = false;
  /// The last solve's plan in the caller's own flattened layout (e.g. v_0..
  /// v_{N-1} then z_1..z_N row-major); the store keeps the doubles bit-exact
  /// and does not interpret them. Finite values only.
  std::vector<double> plan;
  /// Incremented by the store on every state write; 1 after create. Ignored
  /// on input. The daemon passes the revision it read as the expected one
  /// (compare-and-swap), so two interleaved steps of a controller are caught.
  std::int64_t revision = 0;

  /// Field-wise (doubles by value).
  bool operator==(const ControllerStateRecord&) const = default;
};

/// A controller as created plus its current state.
struct ControllerRecord {
  /// 32 hex digits, assigned by CreateController; ignored on input.
  std::string id;
  /// The opaque owner key (see the file comment).
  std::string owner;
  /// The create request as JSON text, stored byte-for-byte and never parsed.
  std::string spec_json;
  /// The scenario matrix, row-major: scenario_rows rows of scenario_cols
  /// values, so scenarios.size() == rows * cols. Finite values only. Drawn
  /// once at create time and kept across resets, so a restarted daemon
  /// steps with exactly the same scenarios.
  std::int64_t scenario_rows = 0;
  std::int64_t scenario_cols = 0;
  std::vector<double> scenarios;
  /// The current state.
  ControllerStateRecord state;
  /// Unix time in milliseconds, assigned by CreateController.
  std::int64_t created_unix_ms = 0;

  /// Field-wise; doubles compare by value, so -0.0 == 0.0 (tests that need
  /// bit-exactness compare bit patterns).
  bool operator==(const ControllerRecord&) const = default;
};

/// What a controller listing shows: everything but the scenarios and the
/// state vectors, which can be megabytes and are not needed to list.
struct ControllerSummary {
  std::string id;                    ///< as in ControllerRecord
  std::string spec_json;             ///< the create request, byte-for-byte
  std::int64_t scenario_rows = 0;    ///< shape of the stored scenario matrix
  std::int64_t scenario_cols = 0;
  std::int64_t step = 0;             ///< state.step
  std::int64_t revision = 0;         ///< state.revision
  std::int64_t created_unix_ms = 0;  ///< Unix time in milliseconds

  /// Field-wise (doubles by value).
  bool operator==(const ControllerSummary&) const = default;
};

/// The life of an experiment. Queued and running are live; the other three
/// are terminal and sticky: once reached, nothing changes the experiment.
enum class ExperimentStatus { kQueued, kRunning, kDone, kFailed, kCancelled };

/// "queued", "running", "done", "failed" or "cancelled" (the API's words,
/// also the values stored in the status column).
const char* ExperimentStatusName(ExperimentStatus status);

/// True for done, failed and cancelled.
bool IsTerminal(ExperimentStatus status);

/// An experiment: its request, where it is, and what it produced.
struct ExperimentRecord {
  /// 32 hex digits, assigned by CreateExperiment.
  std::string id;
  /// The opaque owner key (see the file comment).
  std::string owner;
  /// The create request as JSON text, stored byte-for-byte.
  std::string spec_json;
  /// Where it is; terminal statuses are sticky.
  ExperimentStatus status = ExperimentStatus::kQueued;
  /// Runs the experiment consists of, fixed at create time.
  std::int64_t runs_total = 0;
  /// Runs recorded with AppendExperimentRun (the count of ExperimentRuns).
  std::int64_t runs_done = 0;
  /// The partial (while live) or final result as JSON text; empty until the
  /// runner first writes one.
  std::string result_json;
  /// Why the experiment failed; empty otherwise.
  std::string error;
  /// Unix times in milliseconds, kept by the store.
  std::int64_t created_unix_ms = 0;
  std::int64_t updated_unix_ms = 0;

  /// Field-wise (doubles by value).
  bool operator==(const ExperimentRecord&) const = default;
};

/// The result of one run of an experiment, as recorded.
struct ExperimentRunRecord {
  /// 0-based, below runs_total; unique per experiment.
  std::int64_t run_index = 0;
  /// The run's result as JSON text, stored byte-for-byte.
  std::string run_json;

  /// Field-wise (doubles by value).
  bool operator==(const ExperimentRunRecord&) const = default;
};

/// The answer of a step or reset sent with an Idempotency-Key, as kept with
/// the state it produced (see UpdateControllerState).
struct StoredAnswer {
  /// The client's key: 1..64 characters.
  std::string key;
  /// What identifies the request (e.g. a hash of operation and body), so
  /// that the same key with another request is told apart; opaque here.
  std::string request_digest;
  /// The answer's body as sent, byte-for-byte.
  std::string answer_json;

  /// Field-wise.
  bool operator==(const StoredAnswer&) const = default;
};

/// Limits and durability of a store, beyond the disk's own.
struct StoreOptions {
  /// The database file grows to at most this many bytes (rounded down to
  /// whole pages, SQLite's max_page_count); a write past it fails as a full
  /// disk does (kInsufficientStorage). 0: no limit but the disk's.
  std::int64_t max_database_bytes = 0;
  /// What a commit survives (durability.h); kPower unless the operator
  /// chooses speed.
  Durability durability = Durability::kPower;
};

class SqliteDatabase;
struct PreparedStatements;
class DataDirLock;

/// The store. Create with Open; destroy to close (the destructor flushes
/// nothing that was not already durable, so kill -9 loses nothing either).
class Store {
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
  static StatusOr<std::unique_ptr<Store>> Open(const std::string& data_dir, const StoreOptions& options = {});

  /// How many keyed answers (StoredAnswer) the store keeps per controller:
  /// the newest ones; an older key is forgotten (its repeat is a new step).
  static constexpr std::int64_t kAnswersKeptPerController = 32;

  /// The most state writes one commit carries (group commit; failed ones
  /// count too): bounds how long the first of a group waits behind the
  /// others.
  static constexpr int kLargestCommitGroup = 64;

  /// Closes the connection (checkpointing the WAL) and releases the data
  /// dir lock. Must not run while another thread is inside a method.
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// The data dir given to Open.
  const std::string& data_dir() const { return data_dir_; }

  // ---- Controllers -----------------------------------------------------------

  /// Stores a new controller and returns it as stored: a fresh id,
  /// created_unix_ms, and state.revision = 1. `draft.id`, its times and its
  /// revision are ignored. Fails with kInvalidArgument at "/scenarios/i",
  /// "/state/nominal/i" or "/state/plan/i" for a non-finite value, at
  /// "/scenarios" when the shape does not match the size, at
  /// "/state/plan" for a plan without has_plan, at "/state/step" when
  /// negative. With `max_controllers_of_owner` > 0, fails with
  /// kQuotaExceeded (writing nothing) when the owner already has that many;
  /// counted in the transaction that inserts, so concurrent creates cannot
  /// overshoot.
  StatusOr<ControllerRecord> CreateController(const ControllerRecord& draft, std::int64_t max_controllers_of_owner = 0);

  /// How many controllers `owner` has.
  StatusOr<std::int64_t> CountControllers(const std::string& owner);

  /// The quota check of CreateController alone, for a caller that wants to
  /// refuse before costly work: ok, or kQuotaExceeded as CreateController
  /// would answer now (0: no limit).
  Status CheckControllerQuota(const std::string& owner, std::int64_t max_controllers_of_owner);

  /// The controller `id` of `owner`, bit-exact as last written.
  StatusOr<ControllerRecord> GetController(const std::string& id, const std::string& owner);

  /// Only the state (with its revision) of controller `id` of `owner`, as
  /// GetController has it: what a step reads when the worker already holds
  /// the spec and scenarios (tens of kilobytes it does not need). kNotFound
  /// as GetController.
  StatusOr<ControllerStateRecord> GetControllerState(const std::string& id, const std::string& owner);

  /// The owner key of controller `id`, for a transport whose access control
  /// is not a bearer token (DDS: the domain's, e.g. DDS Security); kNotFound.
  StatusOr<std::string> ControllerOwner(const std::string& id);

  /// The controllers of `owner`, oldest first.
  StatusOr<std::vector<ControllerSummary>> ListControllers(const std::string& owner);

  /// Every controller of every owner, oldest first: for a registry that
  /// reloads everything at daemon start. Holds all scenarios in memory.
  StatusOr<std::vector<ControllerRecord>> AllControllers();

  /// Replaces the state of controller `id` of `owner` if its stored revision
  /// is `expected_revision`, and returns the new revision (expected + 1).
  /// Durable when it returns ok. The daemon promises to run one controller's
  /// steps one at a time, reading the revision before each; a stored revision
  /// other than the expected one means that promise was broken (two steps
  /// interleaved, or a stale cache), so this fails with kAborted and a
  /// message starting "revision conflict" and writes nothing.
  /// Validation as in CreateController, with fields "/nominal/i", "/plan/i",
  /// "/plan" and "/step".
  ///
  /// With `answer`, the answer is stored under its key in the same
  /// transaction (so a state that survives a crash has its answer, and an
  /// answer never outlives a state that was rolled back), and the keys of
  /// the controller beyond the newest kAnswersKeptPerController are
  /// forgotten. The caller looks the key up first (FindAnswer) under the
  /// same per-controller ordering; a key already stored fails with kInternal.
  StatusOr<std::int64_t> UpdateControllerState(const std::string& id, const std::string& owner,
                                               std::int64_t expected_revision,
                                               const ControllerStateRecord& new_state,
                                               const StoredAnswer* answer = nullptr);

  /// The answer stored under `key` for controller `id` of `owner`;
  /// std::nullopt when there is none (never stored, or forgotten).
  /// kNotFound when the controller is missing or another owner's.
  StatusOr<std::optional<StoredAnswer>> FindAnswer(const std::string& id, const std::string& owner,
                                                   const std::string& key);

  /// Deletes controller `id` of `owner` with its state.
  Status DeleteController(const std::string& id, const std::string& owner);

  // ---- Experiments -----------------------------------------------------------

  /// Stores a new experiment, queued, with no runs; returns it as stored.
  /// kInvalidArgument at "/runs" when runs_total is negative. With
  /// `max_queued_runs_of_owner` > 0: kInvalidArgument at "/runs" when
  /// runs_total alone exceeds it (it could never be accepted), and
  /// kQuotaExceeded at "/runs" when the runs not yet finished of the owner's
  /// live experiments plus runs_total exceed it; counted in the inserting
  /// transaction.
  StatusOr<ExperimentRecord> CreateExperiment(const std::string& owner, const std::string& spec_json,
                                              std::int64_t runs_total, std::int64_t max_queued_runs_of_owner = 0);

  /// The runs not yet finished (runs_total - runs_done) of the queued and
  /// running experiments of `owner`.
  StatusOr<std::int64_t> QueuedExperimentRuns(const std::string& owner);

  /// The quota checks of CreateExperiment alone (see CheckControllerQuota).
  Status CheckExperimentRunQuota(const std::string& owner, std::int64_t runs_total,
                                 std::int64_t max_queued_runs_of_owner);

  /// The experiment `id` of `owner`.
  StatusOr<ExperimentRecord> GetExperiment(const std::string& id, const std::string& owner);

  /// The experiments of `owner`, oldest first.
  StatusOr<std::vector<ExperimentRecord>> ListExperiments(const std::string& owner);

  /// For the runner: records the partial result of a live experiment and
  /// marks it running. On a terminal experiment (cancelled meanwhile, say)
  /// it writes nothing and succeeds: the returned record tells the runner
  /// the experiment is over, without a race between "check" and "write".
  StatusOr<ExperimentRecord> UpdateExperimentProgress(const std::string& id, const std::string& partial_result_json);

  /// For the runner: records the result of run `run_index` of a live
  /// experiment, updates runs_done and marks it running, atomically, and
  /// returns the experiment after the write. On a terminal experiment it
  /// writes nothing and returns the record (as UpdateExperimentProgress).
  /// kInvalidArgument at "/run_index" when out of [0, runs_total) or already
  /// recorded (a resumed experiment must skip the runs in ExperimentRuns).
  StatusOr<ExperimentRecord> AppendExperimentRun(const std::string& id, std::int64_t run_index,
                                                 const std::string& run_json);

  /// For the runner: the runs recorded so far, by run_index.
  StatusOr<std::vector<ExperimentRunRecord>> ExperimentRuns(const std::string& id);

  /// For the runner: ends a live experiment with a terminal `status`, the
  /// final result and, for failed, the error. The first terminal status wins:
  /// on an experiment already terminal it writes nothing and returns the
  /// stored record, so the caller sees which ending stuck.
  /// kInvalidArgument at "/status" when `status` is not terminal.
  StatusOr<ExperimentRecord> FinishExperiment(const std::string& id, ExperimentStatus status,
                                              const std::string& result_json, const std::string& error);

  /// DELETE of an experiment by `owner`: cancels it if live, keeping its
  /// runs and partial result; returns the record after the call (a finished
  /// experiment stays as it was).
  StatusOr<ExperimentRecord> CancelExperiment(const std::string& id, const std::string& owner);

  /// State writes committed (UpdateControllerState calls that returned ok)
  /// and the commits that carried them; fewer commits than writes means
  /// group commit shared fsyncs (see the file comment).
  struct CommitCounts {
    std::uint64_t writes = 0;
    std::uint64_t commits = 0;
  };
  CommitCounts commit_counts();

  /// For daemon start: the experiments of every owner still queued or
  /// running, oldest first. A previous daemon died while they were live;
  /// nothing is marked here. The daemon requeues each (skipping the runs
  /// already in ExperimentRuns), or ends it with FinishExperiment(kFailed,
  /// ...) if it cannot resume it, so none is silently lost.
  StatusOr<std::vector<ExperimentRecord>> InterruptedExperiments();

 private:
  Store(std::string data_dir, std::unique_ptr<DataDirLock> lock, std::unique_ptr<SqliteDatabase> db,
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

  std::string data_dir_;
  std::mutex mutex_;
  // Destroyed in reverse order: statements before the connection, the
  // connection before the lock that keeps other processes out.
  std::unique_ptr<DataDirLock> lock_;
  std::unique_ptr<SqliteDatabase> db_;
  std::unique_ptr<PreparedStatements> statements_;
};

}  // namespace drc::store
