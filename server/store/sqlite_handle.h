#pragma once

// RAII owners of the SQLite C API's handles. Every SQLite return code that
// can signal a failure is checked here and turned into a drc::Status carrying
// sqlite3_errmsg, so that the store above never sees a raw result code.
//
// None of these classes lock: a connection and its statements must be used
// by one thread at a time (the Store serializes with its own mutex, and opens
// connections with SQLITE_OPEN_NOMUTEX because that mutex already exists).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "common/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace drc::store {

/// Maps a SQLite result code to a Status: a full disk or database
/// (SQLITE_FULL, and the I/O errors of writing, extending or syncing a file)
/// is kInsufficientStorage; out of memory, a lock held too long, another I/O
/// error, a file that cannot be opened or written is kUnavailable (the store
/// cannot serve now; a repeat may succeed); everything else (corruption,
/// "file is not a database", constraint failures the store did not
/// anticipate) is kInternal. `what` says what was being attempted; `detail`
/// is usually sqlite3_errmsg. Never returns ok.
Status SqliteStatus(int result_code, std::string_view what, std::string_view detail);

/// One prepared statement. Move-only; finalizes on destruction. Parameter
/// indices are 1-based and column indices 0-based, as in the C API.
class SqliteStatement {
 public:
  /// An empty handle (what a moved-from one becomes).
  SqliteStatement() = default;
  /// Ownership moves; `other` becomes empty.
  SqliteStatement(SqliteStatement&& other) noexcept;
  SqliteStatement& operator=(SqliteStatement&& other) noexcept;
  SqliteStatement(const SqliteStatement&) = delete;
  SqliteStatement& operator=(const SqliteStatement&) = delete;
  /// Releases the SQLite handle (see the class comment).
  ~SqliteStatement();

  /// Binds a 64-bit integer to parameter `index`.
  Status BindInt64(int index, std::int64_t value);
  /// Binds text; SQLite copies the bytes (SQLITE_TRANSIENT), so `value` may
  /// die right after the call. Embedded NUL bytes are kept.
  Status BindText(int index, std::string_view value);
  /// Binds a BLOB copied by SQLite. An empty span binds a zero-length BLOB,
  /// not NULL, so that "no values" and "absent" stay distinguishable.
  Status BindBlob(int index, std::span<const unsigned char> bytes);
  /// Binds SQL NULL.
  Status BindNull(int index);

  /// Advances the statement: true when a row is available, false when done.
  /// On failure the statement must still be Reset before reuse.
  StatusOr<bool> Step();
  /// Steps a statement that must not return rows (INSERT/UPDATE/DDL).
  Status Run();
  /// Makes the statement reusable and drops its bindings. The code returned
  /// by sqlite3_reset repeats the last Step's failure, which Step already
  /// reported, so it is deliberately not reported again.
  void Reset();

  /// The extended result code of the connection's last failed call, to tell
  /// one constraint failure from another right after Step failed.
  int LastErrorCode() const;

  /// Column accessors for the current row. Text and BLOB accessors fail with
  /// kResourceExhausted when SQLite could not allocate the converted value,
  /// which the C API signals only through a NULL pointer plus SQLITE_NOMEM.
  std::int64_t ColumnInt64(int column) const;
  /// True when the column holds SQL NULL.
  bool ColumnIsNull(int column) const;
  /// Copies a TEXT column (NULL reads as empty).
  StatusOr<std::string> ColumnText(int column) const;
  /// A view of a BLOB column, valid until the next Step/Reset (NULL reads as
  /// an empty span).
  StatusOr<std::span<const unsigned char>> ColumnBlob(int column) const;

 private:
  friend class SqliteDatabase;
  SqliteStatement(sqlite3* db, sqlite3_stmt* statement) : db_(db), statement_(statement) {}
  Status Failure(int result_code, std::string_view what) const;

  sqlite3* db_ = nullptr;          // not owned: the connection outlives its statements
  sqlite3_stmt* statement_ = nullptr;
};

/// Resets a statement when leaving a scope, so that an early return on error
/// never leaves a statement mid-step holding a read transaction open.
class ScopedReset {
 public:
  explicit ScopedReset(SqliteStatement& statement) : statement_(statement) {}
  ScopedReset(const ScopedReset&) = delete;
  ScopedReset& operator=(const ScopedReset&) = delete;
  ~ScopedReset() { statement_.Reset(); }

 private:
  SqliteStatement& statement_;
};

/// One connection to a database file. Move-only; closes on destruction
/// (sqlite3_close_v2, after the statements prepared from it were destroyed,
/// which the owner must guarantee by declaring statements after the database).
class SqliteDatabase {
 public:
  /// An empty handle (what a moved-from one becomes).
  SqliteDatabase() = default;
  /// Ownership moves; `other` becomes empty.
  SqliteDatabase(SqliteDatabase&& other) noexcept;
  SqliteDatabase& operator=(SqliteDatabase&& other) noexcept;
  SqliteDatabase(const SqliteDatabase&) = delete;
  SqliteDatabase& operator=(const SqliteDatabase&) = delete;
  /// Releases the SQLite handle (see the class comment).
  ~SqliteDatabase();

  /// Opens (creating if missing) the file at `path` for reading and writing,
  /// with extended result codes. SQLite opens lazily: a file that is not a
  /// database only fails at the first statement, so callers must run one.
  static StatusOr<SqliteDatabase> Open(const std::string& path);

  /// Runs one or more SQL statements that return no rows we need.
  Status Execute(const char* sql);
  /// Runs `sql` (one statement) and returns the first column of its first
  /// row as text; kInternal when it returns no row. For PRAGMA queries.
  StatusOr<std::string> QueryText(const char* sql);
  /// Compiles one statement for repeated use.
  StatusOr<SqliteStatement> Prepare(const char* sql);
  /// Rows changed by the last INSERT/UPDATE/DELETE on this connection.
  std::int64_t Changes() const;
  /// False while a transaction is open on this connection.
  bool InAutocommit() const;
  /// Sets how long a statement waits for another connection's lock.
  Status SetBusyTimeout(int milliseconds);

 private:
  explicit SqliteDatabase(sqlite3* db) : db_(db) {}

  sqlite3* db_ = nullptr;
};

}  // namespace drc::store
