#pragma once

#include <cstdint>

#include "server/store/sqlite_handle.h"
#include "common/status.h"

namespace drc::store {

/// The schema version this build writes. A file with a newer version is
/// refused rather than guessed at (an older drcd must not damage it).
inline constexpr std::int64_t kLatestSchemaVersion = 3;

/// Brings the database to kLatestSchemaVersion in one IMMEDIATE transaction
/// (SQLite DDL is transactional, so a crash mid-migration leaves the old
/// version intact). Version 0 is "no schema_version table": an empty file is
/// migrated, but a file that already holds other tables is refused as "not
/// a drcd store" so that pointing --data-dir at someone else's database
/// never writes into it. Must be called outside a transaction.
Status MigrateToLatest(SqliteDatabase& db);

/// MigrateToLatest stopping at `version` (0..kLatestSchemaVersion): for the
/// tests that build a file of an older version, to test its migration with
/// the very statements that made files in the field. A file already at or
/// past `version` is left as it is.
Status MigrateToVersion(SqliteDatabase& db, std::int64_t version);

}  // namespace drc::store
