#include "server/store/sqlite_store_internal.h"

#include <chrono>

#include "server/store/double_blob.h"
#include "server/store/record_checks.h"
#include "server/store/record_rows.h"

namespace drc::store {
namespace {

constexpr const char* kControllerColumns =
    "c.id, c.owner, c.spec_json, c.scenario_rows, c.scenario_cols, c.scenarios, c.created_unix_ms, "
    "s.step, s.nominal, s.plan, s.adaptation, s.revision "
    "FROM controllers AS c JOIN controller_states AS s ON s.controller_id = c.id ";

constexpr const char* kExperimentColumns =
    "id, owner, spec_json, status, runs_total, runs_done, result_json, error, created_unix_ms, updated_unix_ms "
    "FROM experiments ";

}  // namespace

// Decodes a row selected with kControllerColumns.
StatusOr<ControllerRecord> ReadController(const SqliteStatement& statement) {
  RowReader row(statement);
  return ReadControllerColumns(row);
}

// Decodes a row selected with kExperimentColumns.
StatusOr<ExperimentRecord> ReadExperiment(const SqliteStatement& statement) {
  RowReader row(statement);
  return ReadExperimentColumns(row);
}

// Runs a statement of one integer column bound to `owner` (a count or sum).
StatusOr<std::int64_t> CountOf(SqliteStatement& statement, const std::string& owner) {
  ScopedReset reset(statement);
  DRC_RETURN_IF_ERROR(statement.BindText(1, owner));
  StatusOr<bool> row = statement.Step();
  if (!row.ok()) return row.status();
  if (!*row) return Status(StatusCode::kInternal, "an aggregate query returned no row");
  return statement.ColumnInt64(0);
}

Status PrepareAll(SqliteDatabase& db, PreparedStatements& s) {
  struct Entry {
    SqliteStatement* statement;
    std::string sql;
  };
  const std::string controller_select = std::string("SELECT ") + kControllerColumns;
  const std::string experiment_select = std::string("SELECT ") + kExperimentColumns;
  const Entry entries[] = {
      {&s.begin, "BEGIN IMMEDIATE"},
      {&s.commit, "COMMIT"},
      {&s.rollback, "ROLLBACK"},
      {&s.savepoint, "SAVEPOINT state_write"},
      {&s.release_savepoint, "RELEASE state_write"},
      {&s.rollback_to_savepoint, "ROLLBACK TO state_write"},
      {&s.insert_controller,
       "INSERT INTO controllers (id, owner, spec_json, scenario_rows, scenario_cols, scenarios, created_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"},
      {&s.insert_state,
       "INSERT INTO controller_states (controller_id, step, nominal, plan, adaptation, revision, updated_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, ?5, 1, ?6)"},
      {&s.select_controller, controller_select + "WHERE c.id = ?1 AND c.owner = ?2"},
      {&s.select_state,
       "SELECT s.step, s.nominal, s.plan, s.adaptation, s.revision FROM controllers AS c "
       "JOIN controller_states AS s ON s.controller_id = c.id WHERE c.id = ?1 AND c.owner = ?2"},
      {&s.select_controller_owner, "SELECT owner FROM controllers WHERE id = ?1"},
      {&s.count_all_controllers, "SELECT count(*) FROM controllers"},
      {&s.list_controllers,
       "SELECT c.id, c.spec_json, c.scenario_rows, c.scenario_cols, s.step, s.revision, c.created_unix_ms "
       "FROM controllers AS c JOIN controller_states AS s ON s.controller_id = c.id "
       "WHERE c.owner = ?1 ORDER BY c.created_unix_ms, c.id"},
      {&s.update_state,
       "UPDATE controller_states SET step = ?3, nominal = ?4, plan = ?5, adaptation = ?8, "
       "revision = revision + 1, updated_unix_ms = ?6 "
       "WHERE controller_id = ?1 AND revision = ?2 "
       "AND EXISTS (SELECT 1 FROM controllers WHERE id = ?1 AND owner = ?7) "
       "RETURNING revision"},
      {&s.select_revision,
       "SELECT s.revision FROM controller_states AS s JOIN controllers AS c ON c.id = s.controller_id "
       "WHERE c.id = ?1 AND c.owner = ?2"},
      {&s.delete_controller, "DELETE FROM controllers WHERE id = ?1 AND owner = ?2"},
      {&s.count_controllers, "SELECT count(*) FROM controllers WHERE owner = ?1"},
      {&s.select_answer,
       "SELECT a.request_digest, a.answer_json FROM controller_answers AS a "
       "JOIN controllers AS c ON c.id = a.controller_id WHERE a.controller_id = ?1 AND c.owner = ?2 AND a.key = ?3"},
      {&s.insert_answer,
       "INSERT INTO controller_answers (controller_id, key, request_digest, answer_json, revision) "
       "VALUES (?1, ?2, ?3, ?4, ?5)"},
      {&s.forget_old_answers,
       "DELETE FROM controller_answers WHERE controller_id = ?1 AND revision NOT IN "
       "(SELECT revision FROM controller_answers WHERE controller_id = ?1 ORDER BY revision DESC LIMIT ?2)"},
      {&s.insert_experiment,
       "INSERT INTO experiments (id, owner, spec_json, status, runs_total, runs_done, result_json, error, "
       "created_unix_ms, updated_unix_ms) VALUES (?1, ?2, ?3, 'queued', ?4, 0, '', '', ?5, ?5)"},
      {&s.select_experiment, experiment_select + "WHERE id = ?1"},
      {&s.select_owned_experiment, experiment_select + "WHERE id = ?1 AND owner = ?2"},
      {&s.list_experiments, experiment_select + "WHERE owner = ?1 ORDER BY created_unix_ms, id"},
      {&s.select_interrupted,
       experiment_select + "WHERE status IN ('queued', 'running') ORDER BY created_unix_ms, id"},
      {&s.update_progress,
       "UPDATE experiments SET status = 'running', result_json = ?2, updated_unix_ms = ?3 WHERE id = ?1"},
      {&s.insert_run, "INSERT INTO experiment_runs (experiment_id, run_index, run_json) VALUES (?1, ?2, ?3)"},
      {&s.count_runs,
       "UPDATE experiments SET status = 'running', updated_unix_ms = ?2, "
       "runs_done = (SELECT count(*) FROM experiment_runs WHERE experiment_id = ?1) WHERE id = ?1"},
      {&s.select_runs, "SELECT run_index, run_json FROM experiment_runs WHERE experiment_id = ?1 ORDER BY run_index"},
      {&s.select_run_recorded, "SELECT 1 FROM experiment_runs WHERE experiment_id = ?1 AND run_index = ?2"},
      {&s.finish_experiment,
       "UPDATE experiments SET status = ?2, result_json = ?3, error = ?4, updated_unix_ms = ?5 WHERE id = ?1"},
      {&s.count_queued_runs,
       "SELECT coalesce(sum(runs_total - runs_done), 0) FROM experiments "
       "WHERE owner = ?1 AND status IN ('queued', 'running')"},
  };
  for (const Entry& entry : entries) {
    StatusOr<SqliteStatement> prepared = db.Prepare(entry.sql.c_str());
    if (!prepared.ok()) return prepared.status();
    *entry.statement = std::move(*prepared);
  }
  return Status();
}

}  // namespace drc::store
