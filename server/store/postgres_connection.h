#pragma once

// A small RAII wrapper of one libpq connection for PostgresStore: connect
// with the store's session settings, run parameterized statements (binary
// parameters and results, so doubles stay bit-exact and integers need no
// text round trip), and turn the server's SQLSTATE into the store's Status
// codes (postgres_store.h lists them). Not part of the store's contract:
// only server/store/postgres_*.cc include it.

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/status.h"

// libpq's types, so that this header does not pull in libpq-fe.h.
typedef struct pg_conn PGconn;
typedef struct pg_result PGresult;

namespace drc::store {

/// What every connection of a store is opened with: the URL and the
/// session settings of postgres_store.h.
struct PostgresSettings {
  /// The libpq connection URI as given (password included: it is needed
  /// to log in; never put it in a message).
  std::string url;
  /// The URL without its password, for logs (PostgresStore::location()).
  std::string location;
  /// "PostgreSQL at host:port/database": what messages name.
  std::string server;
  /// Every session's statement_timeout; > 0.
  std::chrono::milliseconds statement_timeout{5000};
  /// Sessions set synchronous_commit = off (Durability::kProcess).
  bool synchronous_commit_off = false;
};

/// Parses `url` (a libpq connection URI) into PostgresSettings (location
/// and server description filled in). kInvalidArgument for a URL libpq
/// cannot parse; the message never shows the password.
StatusOr<PostgresSettings> ParsePostgresUrl(const std::string& url);

/// `url` with its password removed (the "user:password@" userinfo part and
/// any "password=" query parameter); a URL without one is returned as is.
std::string WithoutPassword(const std::string& url);

/// The store's code for a server error of class/code `sqlstate` (five
/// characters; empty when the failure has none, as a broken connection):
/// kUnavailable for connection failures, a server shutting down or
/// starting, timeouts, serialization failures, deadlocks, too many
/// connections and out of memory; kInsufficientStorage for a full disk;
/// kInvalidArgument for text that is not valid in the database encoding
/// (a NUL byte, invalid UTF-8); kInternal for anything else.
StatusCode PostgresErrorCode(std::string_view sqlstate);

/// libpq's type identifiers of the parameter types the store sends.
inline constexpr unsigned int kPgBoolOid = 16;
inline constexpr unsigned int kPgByteaOid = 17;
inline constexpr unsigned int kPgInt8Oid = 20;
inline constexpr unsigned int kPgInt4Oid = 23;
inline constexpr unsigned int kPgTextOid = 25;

/// One statement parameter in binary form: its type and bytes, or NULL.
class PgParam {
 public:
  /// A text value, its bytes sent as they are (no terminating NUL needed).
  static PgParam Text(std::string_view value);
  /// A bigint.
  static PgParam Int64(std::int64_t value);
  /// An integer (int4), for the two-key advisory locks.
  static PgParam Int32(std::int32_t value);
  /// A bytea value, its bytes as they are.
  static PgParam Bytes(std::vector<unsigned char> value);
  /// A NULL of type `type` (one of the kPg*Oid).
  static PgParam Null(unsigned int type);

  unsigned int type() const { return type_; }
  bool is_null() const { return is_null_; }
  const std::string& bytes() const { return bytes_; }

 private:
  PgParam(unsigned int type, std::string bytes, bool is_null)
      : type_(type), bytes_(std::move(bytes)), is_null_(is_null) {}
  unsigned int type_;
  std::string bytes_;
  bool is_null_;
};

/// The rows of a statement, in binary form; owns the libpq result.
/// Accessors take a row and column index that must be in range.
class PgResult {
 public:
  explicit PgResult(PGresult* result);
  PgResult(PgResult&& other) noexcept;
  PgResult& operator=(PgResult&& other) noexcept;
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;
  ~PgResult();

  /// Rows returned (0 for a statement without RETURNING).
  int rows() const;
  bool IsNull(int row, int column) const;
  /// The value's bytes (text and bytea alike; empty for NULL).
  std::span<const unsigned char> Bytes(int row, int column) const;
  std::string Text(int row, int column) const;
  /// A bigint column; kInternal when the value is not 8 bytes (a column
  /// of another type: a bug of the statement).
  StatusOr<std::int64_t> Int64(int row, int column) const;
  /// A boolean column; kInternal when the value is not 1 byte.
  StatusOr<bool> Bool(int row, int column) const;

 private:
  PGresult* result_;
};

/// One open session with the server. Not thread-safe: one user at a time
/// (the pool, or the advisory lock session under its mutex).
class PostgresConnection {
 public:
  /// Connects with `settings` (libpq's connect_timeout=5 and TCP
  /// keepalives idle 5 s, 2 probes 2 s apart, unless the URL sets them;
  /// application_name drcd; client_encoding UTF8) and sets the session's
  /// statement_timeout and synchronous_commit. kUnavailable naming the
  /// server when it cannot be reached or refuses the login.
  static StatusOr<std::unique_ptr<PostgresConnection>> Connect(const PostgresSettings& settings);

  /// Closes the session (the server releases its advisory locks and rolls
  /// back an open transaction).
  ~PostgresConnection();
  PostgresConnection(const PostgresConnection&) = delete;
  PostgresConnection& operator=(const PostgresConnection&) = delete;

  /// Runs one statement with `params` ($1, $2, ...) and returns its rows.
  /// A failure is a Status naming the server and `sql`'s first words, with
  /// the code of PostgresErrorCode; last_sqlstate() then has the SQLSTATE.
  StatusOr<PgResult> Exec(const char* sql, std::initializer_list<PgParam> params = {});
  /// Exec for a statement whose rows are not needed.
  Status Run(const char* sql, std::initializer_list<PgParam> params = {});

  /// The SQLSTATE of the last failed Exec ("" when it had none, as for a
  /// broken connection).
  const std::string& last_sqlstate() const { return last_sqlstate_; }
  /// True once libpq reports the connection lost (CONNECTION_BAD): the
  /// session is gone, and with it its locks and transaction.
  bool broken() const;
  /// True when a transaction is open (or failed and not rolled back).
  bool in_transaction() const;
  /// What messages name ("PostgreSQL at host:port/database").
  const std::string& server() const { return server_; }

 private:
  PostgresConnection(PGconn* connection, std::string server) : connection_(connection), server_(std::move(server)) {}
  Status Failure(const std::string& what, PGresult* result);

  PGconn* connection_;
  std::string server_;
  std::string last_sqlstate_;
};

}  // namespace drc::store
