#include "server/store/sqlite_handle.h"

#include <sqlite3.h>

#include <utility>

namespace drc::store {

namespace {

// True for the I/O errors of writing, extending or syncing a file: on a
// full disk SQLite reports ENOSPC as SQLITE_FULL from write(2), but the same
// condition surfaces as one of these when the disk fills while it extends
// the WAL index or syncs.
bool IsWriteIoError(int extended_code) {
  switch (extended_code) {
    case SQLITE_IOERR_WRITE:
    case SQLITE_IOERR_FSYNC:
    case SQLITE_IOERR_DIR_FSYNC:
    case SQLITE_IOERR_TRUNCATE:
    case SQLITE_IOERR_SHMSIZE:
      return true;
    default:
      return false;
  }
}

}  // namespace

Status SqliteStatus(int result_code, std::string_view what, std::string_view detail) {
  std::string message(what);
  message += ": ";
  message += detail;
  message += " (sqlite code " + std::to_string(result_code) + ")";
  if (IsWriteIoError(result_code)) return Status(StatusCode::kInsufficientStorage, std::move(message));
  switch (result_code & 0xff) {  // the primary code of an extended code
    case SQLITE_FULL:
      return Status(StatusCode::kInsufficientStorage, std::move(message));
    case SQLITE_NOMEM:
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_IOERR:  // reads, locks: the store cannot serve now, the request may be repeated
    case SQLITE_CANTOPEN:
    case SQLITE_READONLY:
      return Status(StatusCode::kUnavailable, std::move(message));
    default:
      return Status(StatusCode::kInternal, std::move(message));
  }
}

// ---- SqliteStatement ----------------------------------------------------------

SqliteStatement::SqliteStatement(SqliteStatement&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), statement_(std::exchange(other.statement_, nullptr)) {}

SqliteStatement& SqliteStatement::operator=(SqliteStatement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(statement_);
    db_ = std::exchange(other.db_, nullptr);
    statement_ = std::exchange(other.statement_, nullptr);
  }
  return *this;
}

// sqlite3_finalize's code repeats the last step's failure, already reported.
SqliteStatement::~SqliteStatement() { sqlite3_finalize(statement_); }

Status SqliteStatement::Failure(int result_code, std::string_view what) const {
  std::string full(what);
  if (statement_ != nullptr) {
    const char* sql = sqlite3_sql(statement_);
    if (sql != nullptr) full += std::string(" [") + sql + "]";
  }
  return SqliteStatus(result_code, full, db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(result_code));
}

Status SqliteStatement::BindInt64(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(statement_, index, static_cast<sqlite3_int64>(value));
  if (rc != SQLITE_OK) return Failure(rc, "bind parameter " + std::to_string(index));
  return Status();
}

Status SqliteStatement::BindText(int index, std::string_view value) {
  const int rc = sqlite3_bind_text64(statement_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) return Failure(rc, "bind parameter " + std::to_string(index));
  return Status();
}

Status SqliteStatement::BindBlob(int index, std::span<const unsigned char> bytes) {
  // sqlite3_bind_blob64 with a null pointer binds NULL, so an empty value
  // goes through zeroblob to stay a zero-length BLOB.
  const int rc = bytes.empty() ? sqlite3_bind_zeroblob(statement_, index, 0)
                               : sqlite3_bind_blob64(statement_, index, bytes.data(), bytes.size(), SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) return Failure(rc, "bind parameter " + std::to_string(index));
  return Status();
}

Status SqliteStatement::BindNull(int index) {
  const int rc = sqlite3_bind_null(statement_, index);
  if (rc != SQLITE_OK) return Failure(rc, "bind parameter " + std::to_string(index));
  return Status();
}

StatusOr<bool> SqliteStatement::Step() {
  const int rc = sqlite3_step(statement_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return Failure(rc, "step");
}

Status SqliteStatement::Run() {
  StatusOr<bool> row = Step();
  if (!row.ok()) return row.status();
  if (*row) return Failure(SQLITE_MISUSE, "statement returned a row where none was expected");
  return Status();
}

void SqliteStatement::Reset() {
  sqlite3_reset(statement_);
  sqlite3_clear_bindings(statement_);  // always SQLITE_OK
}

int SqliteStatement::LastErrorCode() const { return sqlite3_extended_errcode(db_); }

std::int64_t SqliteStatement::ColumnInt64(int column) const {
  return static_cast<std::int64_t>(sqlite3_column_int64(statement_, column));
}

bool SqliteStatement::ColumnIsNull(int column) const {
  return sqlite3_column_type(statement_, column) == SQLITE_NULL;
}

StatusOr<std::string> SqliteStatement::ColumnText(int column) const {
  const unsigned char* text = sqlite3_column_text(statement_, column);
  // Byte count after the pointer: the conversion to text happens in the first call.
  const int bytes = sqlite3_column_bytes(statement_, column);
  if (text == nullptr) {
    if (sqlite3_errcode(db_) == SQLITE_NOMEM) return Failure(SQLITE_NOMEM, "read column " + std::to_string(column));
    return std::string();
  }
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(bytes));
}

StatusOr<std::span<const unsigned char>> SqliteStatement::ColumnBlob(int column) const {
  const void* blob = sqlite3_column_blob(statement_, column);
  const int bytes = sqlite3_column_bytes(statement_, column);
  if (blob == nullptr) {
    if (sqlite3_errcode(db_) == SQLITE_NOMEM) return Failure(SQLITE_NOMEM, "read column " + std::to_string(column));
    return std::span<const unsigned char>();
  }
  return std::span<const unsigned char>(static_cast<const unsigned char*>(blob), static_cast<std::size_t>(bytes));
}

// ---- SqliteDatabase -----------------------------------------------------------

SqliteDatabase::SqliteDatabase(SqliteDatabase&& other) noexcept : db_(std::exchange(other.db_, nullptr)) {}

SqliteDatabase& SqliteDatabase::operator=(SqliteDatabase&& other) noexcept {
  if (this != &other) {
    sqlite3_close_v2(db_);
    db_ = std::exchange(other.db_, nullptr);
  }
  return *this;
}

// Nothing to report: sqlite3_close_v2 defers the close instead of failing
// while statements live, and a failed final checkpoint leaves a valid WAL
// that the next open replays.
SqliteDatabase::~SqliteDatabase() { sqlite3_close_v2(db_); }

StatusOr<SqliteDatabase> SqliteDatabase::Open(const std::string& path) {
  sqlite3* db = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  // Even a failed open usually returns a handle, which must be closed.
  SqliteDatabase database(db);
  if (rc != SQLITE_OK) {
    return SqliteStatus(rc, "open " + path, db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  }
  const int extended = sqlite3_extended_result_codes(db, 1);
  if (extended != SQLITE_OK) return SqliteStatus(extended, "enable extended result codes", sqlite3_errmsg(db));
  // SQLite silently falls back to read-only for a write-protected file; the
  // store would then fail at its first write, far from the cause.
  if (sqlite3_db_readonly(db, "main") == 1) {
    return SqliteStatus(SQLITE_READONLY, "open " + path, "the database file is not writable");
  }
  return database;
}

Status SqliteDatabase::Execute(const char* sql) {
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &error);
  if (rc != SQLITE_OK) {
    const std::string detail = error != nullptr ? error : sqlite3_errmsg(db_);
    sqlite3_free(error);
    return SqliteStatus(rc, std::string("execute [") + sql + "]", detail);
  }
  return Status();
}

StatusOr<std::string> SqliteDatabase::QueryText(const char* sql) {
  StatusOr<SqliteStatement> statement = Prepare(sql);
  if (!statement.ok()) return statement.status();
  ScopedReset reset(*statement);
  StatusOr<bool> row = statement->Step();
  if (!row.ok()) return row.status();
  if (!*row) return SqliteStatus(SQLITE_MISUSE, std::string("query [") + sql + "]", "returned no row");
  return statement->ColumnText(0);
}

StatusOr<SqliteStatement> SqliteDatabase::Prepare(const char* sql) {
  sqlite3_stmt* statement = nullptr;
  const int rc = sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, &statement, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(statement);
    return SqliteStatus(rc, std::string("prepare [") + sql + "]", sqlite3_errmsg(db_));
  }
  return SqliteStatement(db_, statement);
}

std::int64_t SqliteDatabase::Changes() const { return static_cast<std::int64_t>(sqlite3_changes64(db_)); }

bool SqliteDatabase::InAutocommit() const { return sqlite3_get_autocommit(db_) != 0; }

Status SqliteDatabase::SetBusyTimeout(int milliseconds) {
  const int rc = sqlite3_busy_timeout(db_, milliseconds);
  if (rc != SQLITE_OK) return SqliteStatus(rc, "set busy timeout", sqlite3_errmsg(db_));
  return Status();
}

}  // namespace drc::store
