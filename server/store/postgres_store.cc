// PostgresStore: opening (settings, pool, migration) and closing, the
// leases and answering claims (postgres_advisory_locks.h), and the run
// claims. The other methods are in postgres_store_controllers.cc and
// postgres_store_experiments.cc.
#include "server/store/postgres_store.h"

#include <optional>
#include <utility>

#include "server/store/postgres_advisory_locks.h"
#include "server/store/postgres_connection.h"
#include "server/store/postgres_pool.h"
#include "server/store/postgres_schema.h"
#include "server/store/postgres_store_internal.h"
#include "server/store/record_checks.h"

namespace drc::store {

// ---- Open / close -----------------------------------------------------------------

PostgresStore::PostgresStore(std::string location, std::shared_ptr<PostgresPool> pool,
                             std::shared_ptr<PostgresAdvisoryLocks> locks)
    : location_(std::move(location)), pool_(std::move(pool)), locks_(std::move(locks)) {}

// Closing the lock session releases this process's leases and answering
// claims at once, rather than when the last lease object ends.
PostgresStore::~PostgresStore() { locks_->Close(); }

StatusOr<std::unique_ptr<PostgresStore>> PostgresStore::Open(const std::string& url, const StoreOptions& options) {
  return Guarded([&]() -> StatusOr<std::unique_ptr<PostgresStore>> {
    if (options.max_database_bytes != 0) {
      return Status::Invalid("/max_database_bytes",
                             "must be 0 for a PostgreSQL store (the server limits the database's size)");
    }
    if (options.max_connections < 2) {
      return Status::Invalid("/max_connections", "must be >= 2 (one is the session of the leases)");
    }
    if (options.statement_timeout.count() <= 0) return Status::Invalid("/statement_timeout", "must be > 0");
    StatusOr<PostgresSettings> settings = ParsePostgresUrl(url);
    if (!settings.ok()) return settings.status();
    settings->statement_timeout = options.statement_timeout;
    settings->synchronous_commit_off = options.durability == Durability::kProcess;

    // One connection of max_connections is the lock session's.
    std::shared_ptr<PostgresPool> pool =
        PostgresPool::Create(*settings, options.max_connections - 1, options.statement_timeout);
    {
      StatusOr<PooledConnection> connection = pool->Acquire();
      if (!connection.ok()) return connection.status();
      Status migrated = MigratePostgresSchema(**connection);
      if (!migrated.ok()) {
        // Failures of the server name it already; the schema's own say
        // which database they are about here.
        if (migrated.message().rfind(settings->server, 0) == 0) return migrated;
        return Status(migrated.code(), settings->server + ": " + migrated.message(), migrated.field());
      }
    }
    std::shared_ptr<PostgresAdvisoryLocks> locks = PostgresAdvisoryLocks::Create(*settings);
    return std::unique_ptr<PostgresStore>(new PostgresStore(settings->location, std::move(pool), std::move(locks)));
  });
}

PostgresStore::CommitCounts PostgresStore::commit_counts() {
  const std::uint64_t writes = state_writes_.load();
  return CommitCounts{writes, writes};
}

// ---- Leases and answering claims -------------------------------------------------------

StatusOr<std::unique_ptr<ControllerLease>> PostgresStore::LeaseController(
    const std::string& id, std::chrono::steady_clock::time_point deadline) {
  return Guarded([&]() { return locks_->Lease(id, deadline); });
}

StatusOr<bool> PostgresStore::ClaimAnswering(const std::string& id) {
  return Guarded([&]() { return locks_->ClaimAnswering(id); });
}

// ---- Run claims -----------------------------------------------------------------------

/// A claimed run: its row locked by the open transaction of the claim's
/// own connection, which Record commits and the destructor rolls back (the
/// pool rolls back what it is given back inside a transaction).
class PostgresStore::RunClaim final : public ExperimentRunClaim {
 public:
  RunClaim(PooledConnection connection, ExperimentRecord experiment, std::int64_t run_index)
      : connection_(std::in_place, std::move(connection)), experiment_(std::move(experiment)), run_index_(run_index) {}
  RunClaim(const RunClaim&) = delete;
  RunClaim& operator=(const RunClaim&) = delete;

  const ExperimentRecord& experiment() const override { return experiment_; }
  std::int64_t run_index() const override { return run_index_; }

  StatusOr<ExperimentRecord> Record(const std::string& run_json) override {
    if (ended_) return Status(StatusCode::kInternal, "a run claim was recorded twice");
    ended_ = true;
    StatusOr<ExperimentRecord> recorded = Guarded([&]() -> StatusOr<ExperimentRecord> {
      PostgresConnection& connection = **connection_;
      const PgParam id = PgParam::Text(experiment_.id);
      // The run row is locked since the claim, the experiment row from
      // here: the order every writer of both takes (no deadlock).
      StatusOr<PgResult> counted = connection.Exec(
          (std::string("UPDATE experiments SET runs_done = runs_done + 1, status = 'running', updated_unix_ms = $2 "
                       "WHERE id = $1 AND status IN ('queued', 'running') RETURNING ") +
           kPgExperimentColumns)
              .c_str(),
          {id, PgParam::Int64(NowUnixMs())});
      if (!counted.ok()) return counted.status();
      if (counted->rows() == 0) {
        // Terminal meanwhile (cancelled, say): nothing is written, and the
        // record tells the runner the experiment is over.
        DRC_RETURN_IF_ERROR(connection.Run("ROLLBACK"));
        StatusOr<PgResult> current = connection.Exec(
            (std::string("SELECT ") + kPgExperimentColumns + "FROM experiments WHERE id = $1").c_str(), {id});
        if (!current.ok()) return current.status();
        if (current->rows() == 0) return ExperimentNotFound(experiment_.id);
        return ReadPgExperiment(*current, 0);
      }
      StatusOr<PgResult> recorded = connection.Exec(
          "UPDATE experiment_runs SET run_json = $3 WHERE experiment_id = $1 AND run_index = $2 AND run_json IS NULL "
          "RETURNING run_index",
          {id, PgParam::Int64(run_index_), PgParam::Text(run_json)});
      if (!recorded.ok()) return recorded.status();
      // The row is locked by this claim: only a broken lock could let
      // another writer record it first.
      if (recorded->rows() != 1) return RunAlreadyRecorded(run_index_);
      StatusOr<ExperimentRecord> after = ReadPgExperiment(*counted, 0);
      if (!after.ok()) return after.status();
      DRC_RETURN_IF_ERROR(connection.Run("COMMIT"));
      return after;
    });
    // The session goes back to the pool now, not when the claim ends: the
    // pool is small, and the runner may hold the claim a while longer.
    connection_.reset();
    return recorded;
  }

 private:
  std::optional<PooledConnection> connection_;
  const ExperimentRecord experiment_;
  const std::int64_t run_index_;
  bool ended_ = false;
};

StatusOr<std::unique_ptr<ExperimentRunClaim>> PostgresStore::ClaimExperimentRun() {
  return Guarded([&]() -> StatusOr<std::unique_ptr<ExperimentRunClaim>> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    DRC_RETURN_IF_ERROR((*connection)->Run("BEGIN"));
    // Rows locked by other claims (of any replica) are skipped, not waited
    // for; a run recorded since this statement's snapshot is re-checked
    // against run_json IS NULL when its row is locked, and skipped too.
    StatusOr<PgResult> found = (*connection)->Exec(
        (std::string("SELECT ") + kPgQualifiedExperimentColumns +
         ", r.run_index FROM experiment_runs AS r JOIN experiments AS e ON e.id = r.experiment_id "
         "WHERE e.status IN ('queued', 'running') AND r.run_json IS NULL "
         "ORDER BY e.created_unix_ms, e.id, r.run_index LIMIT 1 FOR UPDATE OF r SKIP LOCKED")
            .c_str());
    if (!found.ok()) return found.status();
    // Nothing claimable: the pool rolls the empty transaction back.
    if (found->rows() == 0) return std::unique_ptr<ExperimentRunClaim>();
    StatusOr<ExperimentRecord> experiment = ReadPgExperiment(*found, 0);
    if (!experiment.ok()) return experiment.status();
    StatusOr<std::int64_t> run_index = found->Int64(0, 10);
    if (!run_index.ok()) return run_index.status();
    return std::unique_ptr<ExperimentRunClaim>(
        new RunClaim(std::move(*connection), std::move(*experiment), *run_index));
  });
}

}  // namespace drc::store
