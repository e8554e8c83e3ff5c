#pragma once

// The persistent store of drcd: controllers and experiments, behind one
// interface with two backends. SqliteStore (sqlite_store.h) keeps them in
// one SQLite file under the data dir, for one drcd; PostgresStore
// (postgres_store.h) keeps them in a PostgreSQL database that any number
// of drcd replicas share. OpenStore picks one by its location. The store is
// transport-free: the daemon's registry and experiment runner call it; HTTP
// and DDS never see it.
//
// Durability contract (both backends): every method that writes returns
// only after its transaction is committed, so the daemon may send a step's
// answer as soon as UpdateControllerState returns ok. What a commit
// survives is the backend's (SqliteStore: StoreOptions::durability;
// PostgresStore: the server's synchronous_commit and fsync).
//
// Ownership: `owner` is an opaque key chosen by the daemon (a hash of the
// bearer token, never the token itself; any string, empty included, e.g. the
// anonymous loopback user). Methods that take an owner treat an object of
// another owner exactly like a missing one (same kNotFound, same message),
// so an id never reveals that it exists. Methods without an owner are for
// the daemon's own machinery (leases, running experiments), which has
// already checked the owner when the work was accepted.
//
// Replicas: the leases (LeaseController, ClaimAnswering) and the run claims
// (ClaimExperimentRun) are what keeps several processes on one store from
// doing one piece of work twice. With SqliteStore there is only one process
// (the data dir lock keeps others out), so they order that process's own
// threads; with PostgresStore they are PostgreSQL advisory locks and row
// locks, released by the server when a replica's session ends (kill -9
// included), so a dead replica's work passes to a live one.
//
// Threads: a Store may be shared by any number of threads.
//
// Errors: no exception leaves a method. kInvalidArgument (with a JSON
// pointer into the argument) for values the store refuses; kNotFound for
// missing ids; kQuotaExceeded for an owner over a quota the caller passed;
// kInsufficientStorage for a full disk (or a database at its size limit),
// after which nothing of the failed write is stored and the store keeps
// serving reads, and serves writes again once there is room; kUnavailable
// for a store that cannot be reached now (a data dir locked by another
// store, a PostgreSQL server down or restarting, a timeout, no memory):
// the caller may retry, and nothing of the failed write is stored; kAborted
// for a revision conflict; kInternal for a corrupt record and for a broken
// serialization contract (see UpdateControllerState).

#include <chrono>
#include <cstdint>
#include <memory>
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
  /// The controller's online-adaptation state in the caller's own flattened
  /// layout (a window of observed residuals and what it needs to extend
  /// it); empty for a controller without adaptation. Kept bit-exact, not
  /// interpreted. Finite values only.
  std::vector<double> adaptation;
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

/// Limits and durability of a store, beyond the disk's or server's own.
struct StoreOptions {
  /// The database file grows to at most this many bytes (rounded down to
  /// whole pages, SQLite's max_page_count); a write past it fails as a full
  /// disk does (kInsufficientStorage). 0: no limit but the disk's.
  std::int64_t max_database_bytes = 0;
  /// What a commit survives (durability.h); kPower unless the operator
  /// chooses speed. SqliteStore; PostgresStore with kProcess sets
  /// synchronous_commit = off on its sessions.
  Durability durability = Durability::kPower;
  /// PostgresStore: the most connections it opens (>= 2; one is kept for
  /// the answering claims).
  int max_connections = 8;
  /// PostgresStore: a statement running longer fails with kUnavailable.
  std::chrono::milliseconds statement_timeout{5000};
};

/// The exclusive right of this process to step one controller, among
/// every process on the store. Released when destroyed. Holding it is what
/// makes "one step of a controller at a time" hold across replicas; the
/// revision compare-and-swap of UpdateControllerState stays the last line
/// of defence (a lease lost with its connection cannot be noticed before
/// the write).
class ControllerLease {
 public:
  virtual ~ControllerLease() = default;
};

/// One claimed run of a live experiment: no other process (or thread) is
/// given the same run while the claim lives. Destroying it without Record
/// gives the run back, so another claim repeats it; a process that dies
/// gives its claims back the same way.
class ExperimentRunClaim {
 public:
  virtual ~ExperimentRunClaim() = default;
  /// The experiment as it was when the run was claimed.
  virtual const ExperimentRecord& experiment() const = 0;
  /// The claimed run, in [0, runs_total).
  virtual std::int64_t run_index() const = 0;
  /// Records the run's result (as Store::AppendExperimentRun) and ends the
  /// claim; returns the experiment after the write. On an experiment that
  /// became terminal meanwhile it writes nothing and returns the record.
  /// Call at most once.
  virtual StatusOr<ExperimentRecord> Record(const std::string& run_json) = 0;
};

/// The store's interface (see the file comment for the contracts that hold
/// for every method).
class Store {
 public:
  /// How many keyed answers (StoredAnswer) the store keeps per controller:
  /// the newest ones; an older key is forgotten (its repeat is a new step).
  static constexpr std::int64_t kAnswersKeptPerController = 32;

  /// Closes the store. Must not run while another thread is inside a
  /// method. Destroying flushes nothing that was not already durable, so
  /// kill -9 loses nothing either.
  virtual ~Store() = default;

  /// Where the store is, for logs: the data dir (SQLite) or the database
  /// URL without its password (PostgreSQL).
  virtual const std::string& location() const = 0;

  // ---- Controllers -----------------------------------------------------------

  /// Stores a new controller and returns it as stored: a fresh id,
  /// created_unix_ms, and state.revision = 1. `draft.id`, its times and its
  /// revision are ignored. Fails with kInvalidArgument at "/scenarios/i",
  /// "/state/nominal/i", "/state/plan/i" or "/state/adaptation/i" for a
  /// non-finite value, at "/scenarios" when the shape does not match the
  /// size, at "/state/plan" for a plan without has_plan, at "/state/step"
  /// when negative. With `max_controllers_of_owner` > 0, fails with
  /// kQuotaExceeded (writing nothing) when the owner already has that many;
  /// counted in the transaction that inserts, so concurrent creates cannot
  /// overshoot.
  virtual StatusOr<ControllerRecord> CreateController(const ControllerRecord& draft,
                                                      std::int64_t max_controllers_of_owner = 0) = 0;

  /// How many controllers `owner` has.
  virtual StatusOr<std::int64_t> CountControllers(const std::string& owner) = 0;

  /// The quota check of CreateController alone, for a caller that wants to
  /// refuse before costly work: ok, or kQuotaExceeded as CreateController
  /// would answer now (0: no limit).
  Status CheckControllerQuota(const std::string& owner, std::int64_t max_controllers_of_owner);

  /// The controller `id` of `owner`, bit-exact as last written.
  virtual StatusOr<ControllerRecord> GetController(const std::string& id, const std::string& owner) = 0;

  /// Only the state (with its revision) of controller `id` of `owner`, as
  /// GetController has it: what a step reads when the worker already holds
  /// the spec and scenarios (tens of kilobytes it does not need). kNotFound
  /// as GetController.
  virtual StatusOr<ControllerStateRecord> GetControllerState(const std::string& id, const std::string& owner) = 0;

  /// The owner key of controller `id`, for a transport whose access control
  /// is not a bearer token (DDS: the domain's, e.g. DDS Security); kNotFound.
  virtual StatusOr<std::string> ControllerOwner(const std::string& id) = 0;

  /// The controllers of `owner`, oldest first.
  virtual StatusOr<std::vector<ControllerSummary>> ListControllers(const std::string& owner) = 0;

  /// How many controllers the store holds, of every owner.
  virtual StatusOr<std::int64_t> CountAllControllers() = 0;

  /// Replaces the state of controller `id` of `owner` if its stored revision
  /// is `expected_revision`, and returns the new revision (expected + 1).
  /// Durable when it returns ok. The daemon promises to run one controller's
  /// steps one at a time (under its lease), reading the revision before
  /// each; a stored revision other than the expected one means that promise
  /// was broken (two steps interleaved, or a stale cache), so this fails
  /// with kAborted and a message starting "revision conflict" and writes
  /// nothing. Validation as in CreateController, with fields "/nominal/i",
  /// "/plan/i", "/adaptation/i", "/plan" and "/step".
  ///
  /// With `answer`, the answer is stored under its key in the same
  /// transaction (so a state that survives a crash has its answer, and an
  /// answer never outlives a state that was rolled back), and the keys of
  /// the controller beyond the newest kAnswersKeptPerController are
  /// forgotten. The caller looks the key up first (FindAnswer) under the
  /// same lease; a key already stored fails with kInternal.
  virtual StatusOr<std::int64_t> UpdateControllerState(const std::string& id, const std::string& owner,
                                                       std::int64_t expected_revision,
                                                       const ControllerStateRecord& new_state,
                                                       const StoredAnswer* answer = nullptr) = 0;

  /// The answer stored under `key` for controller `id` of `owner`;
  /// std::nullopt when there is none (never stored, or forgotten).
  /// kNotFound when the controller is missing or another owner's.
  virtual StatusOr<std::optional<StoredAnswer>> FindAnswer(const std::string& id, const std::string& owner,
                                                           const std::string& key) = 0;

  /// Deletes controller `id` of `owner` with its state.
  virtual Status DeleteController(const std::string& id, const std::string& owner) = 0;

  /// Waits until this process holds the lease of controller `id` (any id:
  /// a missing controller is not checked here) and returns it; kUnavailable
  /// naming the controller when `deadline` passes first (another process is
  /// stepping it for that long) or the store cannot be reached.
  virtual StatusOr<std::unique_ptr<ControllerLease>> LeaseController(
      const std::string& id, std::chrono::steady_clock::time_point deadline) = 0;

  /// For a transport that broadcasts a measurement to every replica (DDS):
  /// true when this process is the one that answers controller `id`, false
  /// when another live process is. The first process to ask becomes the
  /// answerer and stays it while it lives (and its session with the store);
  /// then the next to ask takes over. Any id, missing controllers included
  /// (their "unknown controller" answer is sent once too).
  virtual StatusOr<bool> ClaimAnswering(const std::string& id) = 0;

  // ---- Experiments -----------------------------------------------------------

  /// Stores a new experiment, queued, with no runs; returns it as stored.
  /// kInvalidArgument at "/runs" when runs_total is negative. With
  /// `max_queued_runs_of_owner` > 0: kInvalidArgument at "/runs" when
  /// runs_total alone exceeds it (it could never be accepted), and
  /// kQuotaExceeded at "/runs" when the runs not yet finished of the owner's
  /// live experiments plus runs_total exceed it; counted in the inserting
  /// transaction.
  virtual StatusOr<ExperimentRecord> CreateExperiment(const std::string& owner, const std::string& spec_json,
                                                      std::int64_t runs_total,
                                                      std::int64_t max_queued_runs_of_owner = 0) = 0;

  /// The runs not yet finished (runs_total - runs_done) of the queued and
  /// running experiments of `owner`.
  virtual StatusOr<std::int64_t> QueuedExperimentRuns(const std::string& owner) = 0;

  /// The quota checks of CreateExperiment alone (see CheckControllerQuota).
  Status CheckExperimentRunQuota(const std::string& owner, std::int64_t runs_total,
                                 std::int64_t max_queued_runs_of_owner);

  /// The experiment `id` of `owner`.
  virtual StatusOr<ExperimentRecord> GetExperiment(const std::string& id, const std::string& owner) = 0;

  /// The experiments of `owner`, oldest first.
  virtual StatusOr<std::vector<ExperimentRecord>> ListExperiments(const std::string& owner) = 0;

  /// For the runner: records the partial result of a live experiment and
  /// marks it running. On a terminal experiment (cancelled meanwhile, say)
  /// it writes nothing and succeeds: the returned record tells the runner
  /// the experiment is over, without a race between "check" and "write".
  virtual StatusOr<ExperimentRecord> UpdateExperimentProgress(const std::string& id,
                                                              const std::string& partial_result_json) = 0;

  /// For the runner: records the result of run `run_index` of a live
  /// experiment, updates runs_done and marks it running, atomically, and
  /// returns the experiment after the write. On a terminal experiment it
  /// writes nothing and returns the record (as UpdateExperimentProgress).
  /// kInvalidArgument at "/run_index" when out of [0, runs_total) or already
  /// recorded. Runners that may share the store claim runs instead
  /// (ClaimExperimentRun), whose Record is this.
  virtual StatusOr<ExperimentRecord> AppendExperimentRun(const std::string& id, std::int64_t run_index,
                                                         const std::string& run_json) = 0;

  /// For the runner: the runs recorded so far, by run_index.
  virtual StatusOr<std::vector<ExperimentRunRecord>> ExperimentRuns(const std::string& id) = 0;

  /// For the runner: ends a live experiment with a terminal `status`, the
  /// final result and, for failed, the error. The first terminal status wins:
  /// on an experiment already terminal it writes nothing and returns the
  /// stored record, so the caller sees which ending stuck.
  /// kInvalidArgument at "/status" when `status` is not terminal.
  virtual StatusOr<ExperimentRecord> FinishExperiment(const std::string& id, ExperimentStatus status,
                                                      const std::string& result_json, const std::string& error) = 0;

  /// DELETE of an experiment by `owner`: cancels it if live, keeping its
  /// runs and partial result; returns the record after the call (a finished
  /// experiment stays as it was).
  virtual StatusOr<ExperimentRecord> CancelExperiment(const std::string& id, const std::string& owner) = 0;

  /// For the runners of every process on the store: claims one run that is
  /// neither recorded nor claimed, of the oldest live experiment that has
  /// one, lowest run_index first; nullptr when there is none. The claim
  /// must not outlive the store.
  virtual StatusOr<std::unique_ptr<ExperimentRunClaim>> ClaimExperimentRun() = 0;

  /// The experiments of every owner still queued or running, oldest first:
  /// after a restart, those a dead process left; at any time, those whose
  /// every run is recorded but which nobody finished yet (their runner died
  /// between the last run and FinishExperiment). Nothing is marked here.
  virtual StatusOr<std::vector<ExperimentRecord>> InterruptedExperiments() = 0;

  /// State writes committed (UpdateControllerState calls that returned ok)
  /// and the commits that carried them; fewer commits than writes means
  /// group commit shared commits (SqliteStore).
  struct CommitCounts {
    std::uint64_t writes = 0;
    std::uint64_t commits = 0;
  };
  virtual CommitCounts commit_counts() = 0;
};

/// Opens the store at `location`: a PostgreSQL connection URI
/// ("postgresql://..." or "postgres://...") opens a PostgresStore on that
/// database; anything else is a data dir for a SqliteStore. Fails as the
/// backend's Open does.
StatusOr<std::unique_ptr<Store>> OpenStore(const std::string& location, const StoreOptions& options = {});

/// True for a location OpenStore opens as PostgreSQL.
bool IsPostgresLocation(const std::string& location);

}  // namespace drc::store
