// SqliteStore's leases and run claims. One process holds the data dir
// (drcd.lock), so they only order this process's threads: a timed mutex per
// controller id, and claim cursors in memory, rebuilt from the recorded runs
// after a restart.
#include <exception>
#include <utility>

#include "server/store/sqlite_store.h"
#include "server/store/sqlite_store_internal.h"

namespace drc::store {

/// A held controller mutex, unlocked when destroyed.
class SqliteStore::Lease final : public ControllerLease {
 public:
  explicit Lease(std::shared_ptr<std::timed_mutex> mutex) : mutex_(std::move(mutex)) {}
  ~Lease() override { mutex_->unlock(); }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;

 private:
  std::shared_ptr<std::timed_mutex> mutex_;
};

/// A claimed run: recorded through AppendExperimentRun, given back to the
/// experiment's cursor when destroyed unrecorded.
class SqliteStore::RunClaim final : public ExperimentRunClaim {
 public:
  RunClaim(SqliteStore& store, ExperimentRecord experiment, std::int64_t run_index)
      : store_(store), experiment_(std::move(experiment)), run_index_(run_index) {}
  ~RunClaim() override {
    if (!recorded_) store_.ReleaseClaim(experiment_.id, run_index_);
  }
  RunClaim(const RunClaim&) = delete;
  RunClaim& operator=(const RunClaim&) = delete;

  const ExperimentRecord& experiment() const override { return experiment_; }
  std::int64_t run_index() const override { return run_index_; }
  StatusOr<ExperimentRecord> Record(const std::string& run_json) override {
    if (recorded_) return Status(StatusCode::kInternal, "a run claim was recorded twice");
    StatusOr<ExperimentRecord> after = store_.AppendExperimentRun(experiment_.id, run_index_, run_json);
    // A failed write stored nothing: the run goes back to be claimed again.
    // A terminal experiment wants no more runs, so nothing goes back; nor
    // does a run that something else recorded meanwhile (a direct
    // AppendExperimentRun), or it would be computed again and again.
    recorded_ = after.ok() || (after.status().code() == StatusCode::kInvalidArgument &&
                               after.status().field() == "/run_index");
    return after;
  }

 private:
  SqliteStore& store_;
  const ExperimentRecord experiment_;
  const std::int64_t run_index_;
  bool recorded_ = false;
};

StatusOr<std::unique_ptr<ControllerLease>> SqliteStore::LeaseController(
    const std::string& id, std::chrono::steady_clock::time_point deadline) {
  try {
    std::shared_ptr<std::timed_mutex> mutex;
    {
      std::lock_guard<std::mutex> guard(leases_mutex_);
      mutex = lease_mutexes_[id].lock();
      if (!mutex) {
        mutex = std::make_shared<std::timed_mutex>();
        lease_mutexes_[id] = mutex;
      }
      // Drop the entries of controllers nobody leases, so the map stays small.
      for (auto it = lease_mutexes_.begin(); it != lease_mutexes_.end();) {
        it = it->second.expired() ? lease_mutexes_.erase(it) : std::next(it);
      }
    }
    if (!mutex->try_lock_until(deadline)) {
      return Status(StatusCode::kUnavailable,
                    "controller " + id + " was being stepped by another request until the deadline passed");
    }
    return std::unique_ptr<ControllerLease>(new Lease(std::move(mutex)));
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::kInternal, std::string("store: ") + e.what());
  }
}

StatusOr<bool> SqliteStore::ClaimAnswering(const std::string&) { return true; }

StatusOr<std::unique_ptr<ExperimentRunClaim>> SqliteStore::ClaimExperimentRun() {
  return Locked([&]() -> StatusOr<std::unique_ptr<ExperimentRunClaim>> {
    StatusOr<std::vector<ExperimentRecord>> live = [&] {
      SqliteStatement& select = statements_->select_interrupted;
      ScopedReset reset(select);
      return ReadAll<ExperimentRecord>(select, ReadExperiment);
    }();
    if (!live.ok()) return live.status();
    std::map<std::string, ClaimCursor> kept;
    const ExperimentRecord* claimed_experiment = nullptr;
    std::int64_t claimed_run = 0;
    for (const ExperimentRecord& experiment : *live) {
      auto found = claim_cursors_.find(experiment.id);
      ClaimCursor cursor = found != claim_cursors_.end() ? std::move(found->second) : ClaimCursor{};
      // Runs given back first (lowest first), then the next never claimed;
      // either is checked against the recorded runs, which something other
      // than a claim may have written.
      while (claimed_experiment == nullptr && (!cursor.returned.empty() || cursor.next < experiment.runs_total)) {
        std::int64_t run = 0;
        if (!cursor.returned.empty()) {
          run = *cursor.returned.begin();
          cursor.returned.erase(cursor.returned.begin());
        } else {
          run = cursor.next++;
        }
        SqliteStatement& recorded = statements_->select_run_recorded;
        ScopedReset reset(recorded);
        DRC_RETURN_IF_ERROR(recorded.BindText(1, experiment.id));
        DRC_RETURN_IF_ERROR(recorded.BindInt64(2, run));
        StatusOr<bool> row = recorded.Step();
        if (!row.ok()) {
          cursor.returned.insert(run);
          kept.emplace(experiment.id, std::move(cursor));
          for (auto& [id, rest] : claim_cursors_) kept.emplace(id, std::move(rest));
          claim_cursors_ = std::move(kept);
          return row.status();
        }
        if (!*row) {
          claimed_experiment = &experiment;
          claimed_run = run;
        }
      }
      kept.emplace(experiment.id, std::move(cursor));
    }
    claim_cursors_ = std::move(kept);
    if (claimed_experiment == nullptr) return std::unique_ptr<ExperimentRunClaim>();
    try {
      return std::unique_ptr<ExperimentRunClaim>(new RunClaim(*this, *claimed_experiment, claimed_run));
    } catch (...) {
      // No claim exists to give the run back when it ends: given back here
      // (the mutex is held; RunClaim's destructor would take it again).
      claim_cursors_[claimed_experiment->id].returned.insert(claimed_run);
      throw;
    }
  });
}

void SqliteStore::ReleaseClaim(const std::string& id, std::int64_t run_index) {
  try {
    std::lock_guard<std::mutex> guard(mutex_);
    // An experiment that ended meanwhile has no cursor any more, and wants
    // the run no more either; the next claim drops the cursor otherwise.
    claim_cursors_[id].returned.insert(run_index);
  } catch (...) {
    // Out of memory in a destructor: the run stays unclaimed until the next
    // start, which rebuilds the cursors from the recorded runs.
  }
}

}  // namespace drc::store
