// SqliteStore's experiment methods: create (with the run quota), progress, runs,
// finish, cancel, and the live experiments found again after a restart.
#include "server/store/sqlite_store.h"

#include <sqlite3.h>

#include <string>
#include <utility>
#include <vector>

#include "server/store/random_id.h"
#include "server/store/record_checks.h"
#include "server/store/record_rows.h"
#include "server/store/sqlite_store_internal.h"

namespace drc::store {

// ---- Experiments ------------------------------------------------------------------

StatusOr<ExperimentRecord> SqliteStore::CreateExperiment(const std::string& owner, const std::string& spec_json,
                                                   std::int64_t runs_total, std::int64_t max_queued_runs_of_owner) {
  if (runs_total < 0) return Status::Invalid("/runs", "must be >= 0");
  DRC_RETURN_IF_ERROR(RunQuotaStatus(0, runs_total, max_queued_runs_of_owner));
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<ExperimentRecord> created = NewExperimentRecord(owner, spec_json, runs_total);
    if (!created.ok()) return created.status();
    ExperimentRecord& record = *created;

    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    if (max_queued_runs_of_owner > 0) {
      StatusOr<std::int64_t> queued = CountOf(statements_->count_queued_runs, owner);
      if (!queued.ok()) return queued.status();
      DRC_RETURN_IF_ERROR(RunQuotaStatus(*queued, runs_total, max_queued_runs_of_owner));
    }
    {
      SqliteStatement& insert = statements_->insert_experiment;
      ScopedReset reset(insert);
      DRC_RETURN_IF_ERROR(insert.BindText(1, record.id));
      DRC_RETURN_IF_ERROR(insert.BindText(2, record.owner));
      DRC_RETURN_IF_ERROR(insert.BindText(3, record.spec_json));
      DRC_RETURN_IF_ERROR(insert.BindInt64(4, record.runs_total));
      DRC_RETURN_IF_ERROR(insert.BindInt64(5, record.created_unix_ms));
      DRC_RETURN_IF_ERROR(insert.Run());
    }
    DRC_RETURN_IF_ERROR(transaction.Commit());
    return record;
  });
}

StatusOr<std::int64_t> SqliteStore::QueuedExperimentRuns(const std::string& owner) {
  return Locked([&]() { return CountOf(statements_->count_queued_runs, owner); });
}

StatusOr<ExperimentRecord> SqliteStore::ExperimentById(const std::string& id) {
  SqliteStatement& select = statements_->select_experiment;
  ScopedReset reset(select);
  DRC_RETURN_IF_ERROR(select.BindText(1, id));
  StatusOr<std::optional<ExperimentRecord>> record = ReadOne<ExperimentRecord>(select, ReadExperiment);
  if (!record.ok()) return record.status();
  if (!record->has_value()) return ExperimentNotFound(id);
  return std::move(**record);
}

StatusOr<ExperimentRecord> SqliteStore::GetExperiment(const std::string& id, const std::string& owner) {
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    SqliteStatement& select = statements_->select_owned_experiment;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    DRC_RETURN_IF_ERROR(select.BindText(2, owner));
    StatusOr<std::optional<ExperimentRecord>> record = ReadOne<ExperimentRecord>(select, ReadExperiment);
    if (!record.ok()) return record.status();
    if (!record->has_value()) return ExperimentNotFound(id);
    return std::move(**record);
  });
}

StatusOr<std::vector<ExperimentRecord>> SqliteStore::ListExperiments(const std::string& owner) {
  return Locked([&]() -> StatusOr<std::vector<ExperimentRecord>> {
    SqliteStatement& list = statements_->list_experiments;
    ScopedReset reset(list);
    DRC_RETURN_IF_ERROR(list.BindText(1, owner));
    return ReadAll<ExperimentRecord>(list, ReadExperiment);
  });
}

StatusOr<ExperimentRecord> SqliteStore::UpdateExperimentProgress(const std::string& id,
                                                           const std::string& partial_result_json) {
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    StatusOr<ExperimentRecord> before = ExperimentById(id);
    if (!before.ok() || IsTerminal(before->status)) return before;
    {
      SqliteStatement& update = statements_->update_progress;
      ScopedReset reset(update);
      DRC_RETURN_IF_ERROR(update.BindText(1, id));
      DRC_RETURN_IF_ERROR(update.BindText(2, partial_result_json));
      DRC_RETURN_IF_ERROR(update.BindInt64(3, NowUnixMs()));
      DRC_RETURN_IF_ERROR(update.Run());
    }
    StatusOr<ExperimentRecord> after = ExperimentById(id);
    if (!after.ok()) return after.status();
    DRC_RETURN_IF_ERROR(transaction.Commit());
    return after;
  });
}

StatusOr<ExperimentRecord> SqliteStore::AppendExperimentRun(const std::string& id, std::int64_t run_index,
                                                      const std::string& run_json) {
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    StatusOr<ExperimentRecord> before = ExperimentById(id);
    if (!before.ok() || IsTerminal(before->status)) return before;
    if (run_index < 0 || run_index >= before->runs_total) {
      return RunIndexOutOfRange(run_index, before->runs_total);
    }
    {
      SqliteStatement& insert = statements_->insert_run;
      ScopedReset reset(insert);
      DRC_RETURN_IF_ERROR(insert.BindText(1, id));
      DRC_RETURN_IF_ERROR(insert.BindInt64(2, run_index));
      DRC_RETURN_IF_ERROR(insert.BindText(3, run_json));
      StatusOr<bool> row = insert.Step();
      if (!row.ok()) {
        // With a valid index, only the primary key (a repeated run) can fail.
        if (insert.LastErrorCode() == SQLITE_CONSTRAINT_PRIMARYKEY) {
          return RunAlreadyRecorded(run_index);
        }
        return row.status();
      }
    }
    {
      SqliteStatement& count = statements_->count_runs;
      ScopedReset reset(count);
      DRC_RETURN_IF_ERROR(count.BindText(1, id));
      DRC_RETURN_IF_ERROR(count.BindInt64(2, NowUnixMs()));
      DRC_RETURN_IF_ERROR(count.Run());
    }
    StatusOr<ExperimentRecord> after = ExperimentById(id);
    if (!after.ok()) return after.status();
    DRC_RETURN_IF_ERROR(transaction.Commit());
    return after;
  });
}

StatusOr<std::vector<ExperimentRunRecord>> SqliteStore::ExperimentRuns(const std::string& id) {
  return Locked([&]() -> StatusOr<std::vector<ExperimentRunRecord>> {
    // Distinguish "no runs yet" from "no such experiment".
    StatusOr<ExperimentRecord> experiment = ExperimentById(id);
    if (!experiment.ok()) return experiment.status();
    SqliteStatement& select = statements_->select_runs;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    return ReadAll<ExperimentRunRecord>(select, [](const SqliteStatement& statement) -> StatusOr<ExperimentRunRecord> {
      RowReader row(statement);
      ExperimentRunRecord run;
      run.run_index = row.Int(0);
      run.run_json = row.Text(1);
      if (!row.status().ok()) return row.status();
      return run;
    });
  });
}

StatusOr<ExperimentRecord> SqliteStore::FinishLocked(const std::string& id, ExperimentStatus status,
                                               const std::string& result_json, const std::string& error) {
  WriteTransaction transaction(*db_, *statements_);
  DRC_RETURN_IF_ERROR(transaction.Begin());
  StatusOr<ExperimentRecord> before = ExperimentById(id);
  if (!before.ok() || IsTerminal(before->status)) return before;
  {
    SqliteStatement& finish = statements_->finish_experiment;
    ScopedReset reset(finish);
    DRC_RETURN_IF_ERROR(finish.BindText(1, id));
    DRC_RETURN_IF_ERROR(finish.BindText(2, ExperimentStatusName(status)));
    DRC_RETURN_IF_ERROR(finish.BindText(3, result_json));
    DRC_RETURN_IF_ERROR(finish.BindText(4, error));
    DRC_RETURN_IF_ERROR(finish.BindInt64(5, NowUnixMs()));
    DRC_RETURN_IF_ERROR(finish.Run());
  }
  StatusOr<ExperimentRecord> after = ExperimentById(id);
  if (!after.ok()) return after.status();
  DRC_RETURN_IF_ERROR(transaction.Commit());
  return after;
}

StatusOr<ExperimentRecord> SqliteStore::FinishExperiment(const std::string& id, ExperimentStatus status,
                                                   const std::string& result_json, const std::string& error) {
  if (!IsTerminal(status)) return Status::Invalid("/status", "must be done, failed or cancelled");
  return Locked([&]() { return FinishLocked(id, status, result_json, error); });
}

StatusOr<ExperimentRecord> SqliteStore::CancelExperiment(const std::string& id, const std::string& owner) {
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    // The owner check and the cancel need not share a transaction: an
    // experiment never changes owner and is never deleted.
    StatusOr<ExperimentRecord> owned = ExperimentById(id);
    if (!owned.ok()) return owned.status();
    if (owned->owner != owner) return ExperimentNotFound(id);
    return FinishLocked(id, ExperimentStatus::kCancelled, owned->result_json, "");
  });
}

StatusOr<std::vector<ExperimentRecord>> SqliteStore::InterruptedExperiments() {
  return Locked([&]() -> StatusOr<std::vector<ExperimentRecord>> {
    SqliteStatement& select = statements_->select_interrupted;
    ScopedReset reset(select);
    return ReadAll<ExperimentRecord>(select, ReadExperiment);
  });
}

}  // namespace drc::store
