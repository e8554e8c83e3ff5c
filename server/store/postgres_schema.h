#pragma once

// The schema of PostgresStore and its migrations.

#include <cstdint>

#include "common/status.h"
#include "server/store/postgres_connection.h"

namespace drc::store {

/// The schema version this build writes (schema_version.version). A
/// database with a newer one is refused rather than guessed at (an older
/// drcd must not damage it).
inline constexpr std::int64_t kLatestPostgresSchemaVersion = 2;

/// Brings the database behind `connection` to kLatestPostgresSchemaVersion
/// in one transaction (PostgreSQL's DDL is transactional: a failure leaves
/// the old version intact), under a transaction-scoped advisory lock of a
/// fixed key, so that replicas starting together migrate once and the
/// others wait and find it done. kInternal when the schema is newer, when
/// the database has a `controllers` table but no drcd schema_version (or a
/// schema_version that is not drcd's), when a table drcd creates exists
/// already, and when the database encoding is neither UTF8 nor SQL_ASCII
/// (the server would convert the store's bytes). Outside a transaction.
Status MigratePostgresSchema(PostgresConnection& connection);

/// MigratePostgresSchema stopping at `version`
/// (0..kLatestPostgresSchemaVersion): for the tests that build a database
/// of an older version, to test its migration with the very statements
/// that made databases in the field. A database already at or past
/// `version` is left as it is.
Status MigratePostgresSchemaToVersion(PostgresConnection& connection, std::int64_t version);

}  // namespace drc::store
