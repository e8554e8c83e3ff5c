// PostgresStore's experiment methods: create (with the run quota and the
// rows of its runs), progress, runs, finish, cancel, and the live
// experiments found again after a restart.
#include <string>
#include <utility>
#include <vector>

#include "server/store/postgres_advisory_locks.h"
#include "server/store/postgres_pool.h"
#include "server/store/postgres_store.h"
#include "server/store/postgres_store_internal.h"
#include "server/store/random_id.h"
#include "server/store/record_checks.h"
#include "server/store/record_rows.h"

namespace drc::store {
namespace {

const std::string kSelectExperiment = std::string("SELECT ") + kPgExperimentColumns + "FROM experiments ";

constexpr const char* kQueuedRunsOfOwner =
    "SELECT coalesce(sum(runs_total - runs_done), 0)::bigint FROM experiments "
    "WHERE owner = $1 AND status IN ('queued', 'running')";

// The experiment `id`, or kNotFound.
StatusOr<ExperimentRecord> ExperimentById(PostgresConnection& connection, const std::string& id) {
  StatusOr<PgResult> found = connection.Exec((kSelectExperiment + "WHERE id = $1").c_str(), {PgParam::Text(id)});
  if (!found.ok()) return found.status();
  if (found->rows() == 0) return ExperimentNotFound(id);
  return ReadPgExperiment(*found, 0);
}

// The single experiment a statement RETURNING kPgExperimentColumns wrote,
// or, when it wrote none (the experiment is terminal, or missing), the
// stored record as ExperimentById has it.
StatusOr<ExperimentRecord> WrittenOrStored(PostgresConnection& connection, const StatusOr<PgResult>& written,
                                           const std::string& id) {
  if (!written.ok()) return written.status();
  if (written->rows() == 0) return ExperimentById(connection, id);
  return ReadPgExperiment(*written, 0);
}

}  // namespace

StatusOr<ExperimentRecord> PostgresStore::CreateExperiment(const std::string& owner, const std::string& spec_json,
                                                           std::int64_t runs_total,
                                                           std::int64_t max_queued_runs_of_owner) {
  if (runs_total < 0) return Status::Invalid("/runs", "must be >= 0");
  DRC_RETURN_IF_ERROR(RunQuotaStatus(0, runs_total, max_queued_runs_of_owner));
  return Guarded([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<ExperimentRecord> created = NewExperimentRecord(owner, spec_json, runs_total);
    if (!created.ok()) return created.status();
    ExperimentRecord& record = *created;

    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    PostgresConnection& session = **connection;
    const bool quota = max_queued_runs_of_owner > 0;
    if (quota) {
      // As CreateController's quota: one owner's creates take turns.
      DRC_RETURN_IF_ERROR(session.Run("BEGIN"));
      DRC_RETURN_IF_ERROR(session.Run(
          "SELECT pg_advisory_xact_lock($1, $2)",
          {PgParam::Int32(kRunQuotaLockSpace), PgParam::Int32(TwoKeyLockKey(owner))}));
      StatusOr<std::int64_t> queued = SingleInt64(session.Exec(kQueuedRunsOfOwner, {PgParam::Text(owner)}));
      if (!queued.ok()) return queued.status();
      DRC_RETURN_IF_ERROR(RunQuotaStatus(*queued, runs_total, max_queued_runs_of_owner));
    }
    // The experiment and the (unrecorded) rows of its runs in one statement.
    DRC_RETURN_IF_ERROR(session.Run(
        "WITH e AS (INSERT INTO experiments (id, owner, spec_json, status, runs_total, runs_done, result_json, error, "
        "created_unix_ms, updated_unix_ms) VALUES ($1, $2, $3, 'queued', $4, 0, '', '', $5, $5) RETURNING id) "
        "INSERT INTO experiment_runs (experiment_id, run_index) "
        "SELECT e.id, run FROM e, generate_series(0::bigint, $4 - 1) AS run",
        {PgParam::Text(record.id), PgParam::Text(owner), PgParam::Text(spec_json), PgParam::Int64(runs_total),
         PgParam::Int64(record.created_unix_ms)}));
    if (quota) DRC_RETURN_IF_ERROR(session.Run("COMMIT"));
    return record;
  });
}

StatusOr<std::int64_t> PostgresStore::QueuedExperimentRuns(const std::string& owner) {
  return Guarded([&]() -> StatusOr<std::int64_t> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    return SingleInt64((*connection)->Exec(kQueuedRunsOfOwner, {PgParam::Text(owner)}));
  });
}

StatusOr<ExperimentRecord> PostgresStore::GetExperiment(const std::string& id, const std::string& owner) {
  return Guarded([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> found = (*connection)->Exec((kSelectExperiment + "WHERE id = $1 AND owner = $2").c_str(),
                                                   {PgParam::Text(id), PgParam::Text(owner)});
    if (!found.ok()) return found.status();
    if (found->rows() == 0) return ExperimentNotFound(id);
    return ReadPgExperiment(*found, 0);
  });
}

StatusOr<std::vector<ExperimentRecord>> PostgresStore::ListExperiments(const std::string& owner) {
  return Guarded([&]() -> StatusOr<std::vector<ExperimentRecord>> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> listed = (*connection)->Exec(
        (kSelectExperiment + "WHERE owner = $1 ORDER BY created_unix_ms, id").c_str(), {PgParam::Text(owner)});
    if (!listed.ok()) return listed.status();
    return ReadPgRows<ExperimentRecord>(*listed, [](const PgResult& result, int row) {
      return ReadPgExperiment(result, row);
    });
  });
}

StatusOr<ExperimentRecord> PostgresStore::UpdateExperimentProgress(const std::string& id,
                                                                   const std::string& partial_result_json) {
  return Guarded([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    // A terminal status is sticky, so "written nothing" read afterwards is
    // still what stopped the write.
    StatusOr<PgResult> written = (*connection)->Exec(
        (std::string("UPDATE experiments SET status = 'running', result_json = $2, updated_unix_ms = $3 "
                     "WHERE id = $1 AND status IN ('queued', 'running') RETURNING ") +
         kPgExperimentColumns)
            .c_str(),
        {PgParam::Text(id), PgParam::Text(partial_result_json), PgParam::Int64(NowUnixMs())});
    return WrittenOrStored(**connection, written, id);
  });
}

StatusOr<ExperimentRecord> PostgresStore::AppendExperimentRun(const std::string& id, std::int64_t run_index,
                                                              const std::string& run_json) {
  return Guarded([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    PostgresConnection& session = **connection;
    DRC_RETURN_IF_ERROR(session.Run("BEGIN"));
    StatusOr<ExperimentRecord> before = ExperimentById(session, id);
    if (!before.ok() || IsTerminal(before->status)) return before;
    if (run_index < 0 || run_index >= before->runs_total) return RunIndexOutOfRange(run_index, before->runs_total);
    // The run row first, then the experiment row: the order of a claim's
    // Record, so the two never deadlock. A run claimed elsewhere is waited
    // for (at most statement_timeout): recorded by then, or given back.
    const PgParam experiment_id = PgParam::Text(id);
    StatusOr<PgResult> run = session.Exec(
        "SELECT run_json IS NOT NULL FROM experiment_runs WHERE experiment_id = $1 AND run_index = $2 FOR UPDATE",
        {experiment_id, PgParam::Int64(run_index)});
    if (!run.ok()) return run.status();
    if (run->rows() == 0) {
      return Status(StatusCode::kInternal,
                    "corrupt store: run " + std::to_string(run_index) + " of experiment " + id + " has no row");
    }
    StatusOr<bool> recorded = run->Bool(0, 0);
    if (!recorded.ok()) return recorded.status();
    if (*recorded) return RunAlreadyRecorded(run_index);
    StatusOr<PgResult> counted = session.Exec(
        (std::string("UPDATE experiments SET runs_done = runs_done + 1, status = 'running', updated_unix_ms = $2 "
                     "WHERE id = $1 AND status IN ('queued', 'running') RETURNING ") +
         kPgExperimentColumns)
            .c_str(),
        {experiment_id, PgParam::Int64(NowUnixMs())});
    if (!counted.ok()) return counted.status();
    if (counted->rows() == 0) {
      // Became terminal while this call waited for the run row.
      DRC_RETURN_IF_ERROR(session.Run("ROLLBACK"));
      return ExperimentById(session, id);
    }
    DRC_RETURN_IF_ERROR(session.Run(
        "UPDATE experiment_runs SET run_json = $3 WHERE experiment_id = $1 AND run_index = $2",
        {experiment_id, PgParam::Int64(run_index), PgParam::Text(run_json)}));
    StatusOr<ExperimentRecord> after = ReadPgExperiment(*counted, 0);
    if (!after.ok()) return after.status();
    DRC_RETURN_IF_ERROR(session.Run("COMMIT"));
    return after;
  });
}

StatusOr<std::vector<ExperimentRunRecord>> PostgresStore::ExperimentRuns(const std::string& id) {
  return Guarded([&]() -> StatusOr<std::vector<ExperimentRunRecord>> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    // One row of NULLs for an experiment with no run recorded, none for a
    // missing experiment.
    StatusOr<PgResult> runs = (*connection)->Exec(
        "SELECT r.run_index, r.run_json FROM experiments AS e "
        "LEFT JOIN experiment_runs AS r ON r.experiment_id = e.id AND r.run_json IS NOT NULL "
        "WHERE e.id = $1 ORDER BY r.run_index",
        {PgParam::Text(id)});
    if (!runs.ok()) return runs.status();
    if (runs->rows() == 0) return ExperimentNotFound(id);
    std::vector<ExperimentRunRecord> recorded;
    for (int row = 0; row < runs->rows(); ++row) {
      if (runs->IsNull(row, 0)) continue;
      StatusOr<std::int64_t> index = runs->Int64(row, 0);
      if (!index.ok()) return index.status();
      recorded.push_back(ExperimentRunRecord{*index, runs->Text(row, 1)});
    }
    return recorded;
  });
}

StatusOr<ExperimentRecord> PostgresStore::EndExperiment(const std::string& id, const std::string* owner,
                                                        ExperimentStatus status, const std::string* result_json,
                                                        const std::string& error) {
  return Guarded([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    const PgParam experiment_id = PgParam::Text(id);
    const PgParam owner_param = owner != nullptr ? PgParam::Text(*owner) : PgParam::Null(kPgTextOid);
    // The first terminal status wins: the update matches live experiments
    // only, and what stopped it is read afterwards (terminal is sticky).
    StatusOr<PgResult> written = (*connection)->Exec(
        (std::string("UPDATE experiments SET status = $2, result_json = coalesce($3, result_json), error = $4, "
                     "updated_unix_ms = $5 "
                     "WHERE id = $1 AND ($6::text IS NULL OR owner = $6) AND status IN ('queued', 'running') "
                     "RETURNING ") +
         kPgExperimentColumns)
            .c_str(),
        {experiment_id, PgParam::Text(ExperimentStatusName(status)),
         result_json != nullptr ? PgParam::Text(*result_json) : PgParam::Null(kPgTextOid), PgParam::Text(error),
         PgParam::Int64(NowUnixMs()), owner_param});
    if (!written.ok()) return written.status();
    if (written->rows() == 1) return ReadPgExperiment(*written, 0);
    StatusOr<PgResult> stored = (*connection)->Exec(
        (kSelectExperiment + "WHERE id = $1 AND ($2::text IS NULL OR owner = $2)").c_str(), {experiment_id, owner_param});
    if (!stored.ok()) return stored.status();
    if (stored->rows() == 0) return ExperimentNotFound(id);
    return ReadPgExperiment(*stored, 0);
  });
}

StatusOr<ExperimentRecord> PostgresStore::FinishExperiment(const std::string& id, ExperimentStatus status,
                                                           const std::string& result_json, const std::string& error) {
  if (!IsTerminal(status)) return Status::Invalid("/status", "must be done, failed or cancelled");
  return EndExperiment(id, nullptr, status, &result_json, error);
}

StatusOr<ExperimentRecord> PostgresStore::CancelExperiment(const std::string& id, const std::string& owner) {
  // The partial result stays; a live experiment has no error to keep.
  return EndExperiment(id, &owner, ExperimentStatus::kCancelled, nullptr, "");
}

StatusOr<std::vector<ExperimentRecord>> PostgresStore::InterruptedExperiments() {
  return Guarded([&]() -> StatusOr<std::vector<ExperimentRecord>> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> live = (*connection)->Exec(
        (kSelectExperiment + "WHERE status IN ('queued', 'running') ORDER BY created_unix_ms, id").c_str());
    if (!live.ok()) return live.status();
    return ReadPgRows<ExperimentRecord>(*live, [](const PgResult& result, int row) {
      return ReadPgExperiment(result, row);
    });
  });
}

}  // namespace drc::store
