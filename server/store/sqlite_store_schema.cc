#include "server/store/sqlite_store_schema.h"

#include <exception>
#include <string>

namespace drc::store {
namespace {

// The statements that take the schema from version i to i + 1. Append new
// steps; never edit a released one (files in the field already ran it).
//
// Why the state has its own table: a step rewrites the state row, and SQLite
// rewrites a whole row on UPDATE; keeping the (possibly megabytes of)
// scenarios in a row that steps never touch keeps a step's write, and so its
// fsync'd WAL frames, proportional to the state alone.
constexpr const char* kMigrations[] = {
    // 0 -> 1
    R"sql(
CREATE TABLE controllers (
  id              TEXT PRIMARY KEY NOT NULL,
  owner           TEXT NOT NULL,
  spec_json       TEXT NOT NULL,
  scenario_rows   INTEGER NOT NULL CHECK (scenario_rows >= 0),
  scenario_cols   INTEGER NOT NULL CHECK (scenario_cols >= 0),
  scenarios       BLOB NOT NULL
                  CHECK (length(scenarios) = 8 * scenario_rows * scenario_cols),
  created_unix_ms INTEGER NOT NULL
) STRICT;
CREATE INDEX controllers_by_owner ON controllers (owner, created_unix_ms, id);

CREATE TABLE controller_states (
  controller_id   TEXT PRIMARY KEY NOT NULL
                  REFERENCES controllers (id) ON DELETE CASCADE,
  step            INTEGER NOT NULL CHECK (step >= 0),
  nominal         BLOB NOT NULL CHECK (length(nominal) % 8 = 0),
  plan            BLOB CHECK (plan IS NULL OR length(plan) % 8 = 0),
  revision        INTEGER NOT NULL CHECK (revision >= 1),
  updated_unix_ms INTEGER NOT NULL
) STRICT;

CREATE TABLE experiments (
  id              TEXT PRIMARY KEY NOT NULL,
  owner           TEXT NOT NULL,
  spec_json       TEXT NOT NULL,
  status          TEXT NOT NULL
                  CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
  runs_total      INTEGER NOT NULL CHECK (runs_total >= 0),
  runs_done       INTEGER NOT NULL CHECK (runs_done BETWEEN 0 AND runs_total),
  result_json     TEXT NOT NULL,
  error           TEXT NOT NULL,
  created_unix_ms INTEGER NOT NULL,
  updated_unix_ms INTEGER NOT NULL
) STRICT;
CREATE INDEX experiments_by_owner ON experiments (owner, created_unix_ms, id);
CREATE INDEX experiments_by_status ON experiments (status, created_unix_ms, id);

CREATE TABLE experiment_runs (
  experiment_id   TEXT NOT NULL REFERENCES experiments (id) ON DELETE CASCADE,
  run_index       INTEGER NOT NULL CHECK (run_index >= 0),
  run_json        TEXT NOT NULL,
  PRIMARY KEY (experiment_id, run_index)
) STRICT, WITHOUT ROWID;
)sql",
    // 1 -> 2: the answers of steps and resets sent with an Idempotency-Key,
    // written in the transaction of the state they produced, so that a
    // repeated request after a lost answer (or a kill -9) gets the stored
    // answer instead of a second step. `revision` is the state revision the
    // answer produced: the store keeps the newest few per controller.
    R"sql(
CREATE TABLE controller_answers (
  controller_id   TEXT NOT NULL REFERENCES controllers (id) ON DELETE CASCADE,
  key             TEXT NOT NULL CHECK (length(key) BETWEEN 1 AND 64),
  request_digest  TEXT NOT NULL,
  answer_json     TEXT NOT NULL,
  revision        INTEGER NOT NULL CHECK (revision >= 1),
  PRIMARY KEY (controller_id, key)
) STRICT, WITHOUT ROWID;
CREATE INDEX controller_answers_by_revision ON controller_answers (controller_id, revision);
)sql",
    // 2 -> 3: the online-adaptation state of a controller (a window of
    // observed residuals), so that an adaptive controller survives a
    // restart. NULL for a controller without one, which is also what every
    // row written before this step reads as.
    R"sql(
ALTER TABLE controller_states ADD COLUMN adaptation BLOB
  CHECK (adaptation IS NULL OR length(adaptation) % 8 = 0);
)sql",
};

constexpr std::int64_t kMigrationCount = static_cast<std::int64_t>(sizeof kMigrations / sizeof kMigrations[0]);
static_assert(kMigrationCount == kLatestSchemaVersion);

// Runs the migration to `target` inside an open transaction.
Status MigrateInTransaction(SqliteDatabase& db, std::int64_t target) {
  StatusOr<std::string> has_version_table =
      db.QueryText("SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = 'schema_version'");
  if (!has_version_table.ok()) return has_version_table.status();

  std::int64_t version = 0;
  if (*has_version_table == "0") {
    StatusOr<std::string> other_tables =
        db.QueryText("SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite_%'");
    if (!other_tables.ok()) return other_tables.status();
    if (*other_tables != "0") {
      return Status(StatusCode::kInternal,
                    "not a drcd store: the database has tables but no schema_version (refusing to write into it)");
    }
    DRC_RETURN_IF_ERROR(db.Execute(
        "CREATE TABLE schema_version ("
        "  singleton INTEGER PRIMARY KEY CHECK (singleton = 1),"
        "  version   INTEGER NOT NULL) STRICT;"
        "INSERT INTO schema_version (singleton, version) VALUES (1, 0);"));
  } else {
    StatusOr<std::string> stored = db.QueryText("SELECT version FROM schema_version WHERE singleton = 1");
    if (!stored.ok()) return stored.status();
    try {
      version = std::stoll(*stored);
    } catch (const std::exception&) {
      return Status(StatusCode::kInternal, "corrupt store: schema_version is '" + *stored + "'");
    }
  }

  if (version > kLatestSchemaVersion) {
    return Status(StatusCode::kInternal, "store schema version " + std::to_string(version) +
                                             " is newer than this drcd understands (" +
                                             std::to_string(kLatestSchemaVersion) + ")");
  }
  if (version < 0) return Status(StatusCode::kInternal, "corrupt store: negative schema version");
  for (; version < target; ++version) {
    DRC_RETURN_IF_ERROR(db.Execute(kMigrations[version]));
    const std::string bump = "UPDATE schema_version SET version = " + std::to_string(version + 1) + ";";
    DRC_RETURN_IF_ERROR(db.Execute(bump.c_str()));
  }
  return Status();
}

}  // namespace

Status MigrateToLatest(SqliteDatabase& db) { return MigrateToVersion(db, kLatestSchemaVersion); }

Status MigrateToVersion(SqliteDatabase& db, std::int64_t version) {
  if (version < 0 || version > kLatestSchemaVersion) {
    return Status(StatusCode::kInternal, "no schema version " + std::to_string(version) + " to migrate to");
  }
  DRC_RETURN_IF_ERROR(db.Execute("BEGIN IMMEDIATE"));
  Status migrated = MigrateInTransaction(db, version);
  if (!migrated.ok()) {
    // The rollback's own failure cannot be more informative than `migrated`,
    // and SQLite rolls back by itself when the connection closes.
    (void)db.Execute("ROLLBACK");
    return migrated;
  }
  return db.Execute("COMMIT");
}

}  // namespace drc::store
