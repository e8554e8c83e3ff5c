#include "server/store/postgres_schema.h"

#include <string>
#include <vector>

#include "server/store/postgres_advisory_locks.h"

namespace drc::store {
namespace {

// The statements that take the schema from version i to i + 1 (one
// statement each: the extended protocol runs one at a time). Append new
// steps; never edit a released one (databases in the field already ran it).
//
// As in the SQLite schema, the state has its own table, so that a step
// rewrites the state row only, never the (possibly megabytes of)
// scenarios; its fillfactor leaves room on each page, so that the update
// of a state row stays on its page (a HOT update, no index to touch).
// Doubles are bytea of 8 bytes each (double_blob.h). Every run row of an
// experiment exists from its creation, run_json NULL until recorded, so
// that a run claim has a row to lock (FOR UPDATE SKIP LOCKED).
const std::vector<std::vector<const char*>> kMigrations = {
    // 0 -> 1
    {
        R"sql(CREATE TABLE controllers (
  id              text PRIMARY KEY,
  owner           text NOT NULL,
  spec_json       text NOT NULL,
  scenario_rows   bigint NOT NULL CHECK (scenario_rows >= 0),
  scenario_cols   bigint NOT NULL CHECK (scenario_cols >= 0),
  scenarios       bytea NOT NULL
                  CHECK (octet_length(scenarios) = 8 * scenario_rows * scenario_cols),
  created_unix_ms bigint NOT NULL))sql",
        "CREATE INDEX controllers_by_owner ON controllers (owner, created_unix_ms, id)",
        R"sql(CREATE TABLE controller_states (
  controller_id   text PRIMARY KEY REFERENCES controllers (id) ON DELETE CASCADE,
  step            bigint NOT NULL CHECK (step >= 0),
  nominal         bytea NOT NULL CHECK (octet_length(nominal) % 8 = 0),
  plan            bytea CHECK (plan IS NULL OR octet_length(plan) % 8 = 0),
  revision        bigint NOT NULL CHECK (revision >= 1),
  updated_unix_ms bigint NOT NULL) WITH (fillfactor = 50))sql",
        // The answers of keyed steps and resets, written in the transaction
        // of the state they produced; `revision` is that state's revision:
        // the newest few per controller are kept.
        R"sql(CREATE TABLE controller_answers (
  controller_id   text NOT NULL REFERENCES controllers (id) ON DELETE CASCADE,
  key             text NOT NULL CHECK (length(key) BETWEEN 1 AND 64),
  request_digest  text NOT NULL,
  answer_json     text NOT NULL,
  revision        bigint NOT NULL CHECK (revision >= 1),
  PRIMARY KEY (controller_id, key)))sql",
        "CREATE INDEX controller_answers_by_revision ON controller_answers (controller_id, revision)",
        R"sql(CREATE TABLE experiments (
  id              text PRIMARY KEY,
  owner           text NOT NULL,
  spec_json       text NOT NULL,
  status          text NOT NULL
                  CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
  runs_total      bigint NOT NULL CHECK (runs_total >= 0),
  runs_done       bigint NOT NULL CHECK (runs_done BETWEEN 0 AND runs_total),
  result_json     text NOT NULL,
  error           text NOT NULL,
  created_unix_ms bigint NOT NULL,
  updated_unix_ms bigint NOT NULL))sql",
        "CREATE INDEX experiments_by_owner ON experiments (owner, created_unix_ms, id)",
        "CREATE INDEX experiments_by_status ON experiments (status, created_unix_ms, id)",
        R"sql(CREATE TABLE experiment_runs (
  experiment_id   text NOT NULL REFERENCES experiments (id) ON DELETE CASCADE,
  run_index       bigint NOT NULL CHECK (run_index >= 0),
  run_json        text,
  PRIMARY KEY (experiment_id, run_index)))sql",
        "CREATE INDEX experiment_runs_unrecorded ON experiment_runs (experiment_id, run_index) "
        "WHERE run_json IS NULL",
    },
    // 1 -> 2: the online-adaptation state of a controller (a window of
    // observed residuals), so that an adaptive controller survives a
    // restart. NULL for a controller without one, which is also what every
    // row written before this step reads as; adding a nullable column
    // without a default rewrites no row.
    {
        "ALTER TABLE controller_states ADD COLUMN adaptation bytea "
        "CHECK (adaptation IS NULL OR octet_length(adaptation) % 8 = 0)",
    },
};

static_assert(kLatestPostgresSchemaVersion == 2, "kMigrations has one step per version");

Status NotADrcdStore(const std::string& why) {
  return Status(StatusCode::kInternal, "not a drcd store: " + why + " (refusing to write into it)");
}

// The migration to `target` inside an open transaction.
Status MigrateInTransaction(PostgresConnection& connection, std::int64_t target) {
  DRC_RETURN_IF_ERROR(connection.Run("SELECT pg_advisory_xact_lock($1, $2)",
                                     {PgParam::Int32(kSchemaLockSpace), PgParam::Int32(0)}));
  StatusOr<PgResult> encoding = connection.Exec("SELECT current_setting('server_encoding')");
  if (!encoding.ok()) return encoding.status();
  const std::string server_encoding = encoding->Text(0, 0);
  if (server_encoding != "UTF8" && server_encoding != "SQL_ASCII") {
    return Status(StatusCode::kInternal, connection.server() + " has encoding " + server_encoding +
                                             ": drcd stores its text byte-for-byte and needs a UTF8 database");
  }

  StatusOr<PgResult> tables = connection.Exec(
      "SELECT to_regclass('schema_version') IS NOT NULL, to_regclass('controllers') IS NOT NULL");
  if (!tables.ok()) return tables.status();
  StatusOr<bool> has_version_table = tables->Bool(0, 0);
  StatusOr<bool> has_controllers = tables->Bool(0, 1);
  if (!has_version_table.ok()) return has_version_table.status();
  if (!has_controllers.ok()) return has_controllers.status();

  std::int64_t version = 0;
  if (!*has_version_table) {
    if (*has_controllers) return NotADrcdStore("the database has a controllers table but no schema_version");
    DRC_RETURN_IF_ERROR(connection.Run(
        "CREATE TABLE schema_version (singleton integer PRIMARY KEY CHECK (singleton = 1), version bigint NOT NULL)"));
    DRC_RETURN_IF_ERROR(connection.Run("INSERT INTO schema_version (singleton, version) VALUES (1, 0)"));
  } else {
    StatusOr<PgResult> stored = connection.Exec("SELECT version FROM schema_version WHERE singleton = 1");
    if (!stored.ok()) return NotADrcdStore("its schema_version table is not drcd's: " + stored.status().message());
    if (stored->rows() != 1) return Status(StatusCode::kInternal, "corrupt store: schema_version has no row");
    StatusOr<std::int64_t> read = stored->Int64(0, 0);
    if (!read.ok()) return NotADrcdStore("its schema_version table is not drcd's");
    version = *read;
  }

  if (version > kLatestPostgresSchemaVersion) {
    return Status(StatusCode::kInternal, "store schema version " + std::to_string(version) +
                                             " is newer than this drcd understands (" +
                                             std::to_string(kLatestPostgresSchemaVersion) + ")");
  }
  if (version < 0) return Status(StatusCode::kInternal, "corrupt store: negative schema version");
  for (; version < target; ++version) {
    for (const char* statement : kMigrations[static_cast<std::size_t>(version)]) {
      Status ran = connection.Run(statement);
      if (!ran.ok() && connection.last_sqlstate() == "42P07") {  // duplicate_table
        return NotADrcdStore("it already has a table or index drcd creates: " + ran.message());
      }
      DRC_RETURN_IF_ERROR(ran);
    }
    DRC_RETURN_IF_ERROR(connection.Run("UPDATE schema_version SET version = $1", {PgParam::Int64(version + 1)}));
  }
  return Status();
}

}  // namespace

Status MigratePostgresSchema(PostgresConnection& connection) {
  return MigratePostgresSchemaToVersion(connection, kLatestPostgresSchemaVersion);
}

Status MigratePostgresSchemaToVersion(PostgresConnection& connection, std::int64_t version) {
  if (version < 0 || version > kLatestPostgresSchemaVersion) {
    return Status(StatusCode::kInternal, "no schema version " + std::to_string(version) + " to migrate to");
  }
  DRC_RETURN_IF_ERROR(connection.Run("BEGIN"));
  Status migrated = MigrateInTransaction(connection, version);
  if (!migrated.ok()) {
    // The rollback's own failure cannot be more informative than
    // `migrated`, and the server rolls back when the session ends.
    (void)connection.Run("ROLLBACK");
    return migrated;
  }
  return connection.Run("COMMIT");
}

}  // namespace drc::store
