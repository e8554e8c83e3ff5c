#include "server/store/postgres_connection.h"

#include <libpq-fe.h>

#include <cstring>
#include <utility>

namespace drc::store {
namespace {

constexpr std::string_view kSchemes[] = {"postgresql://", "postgres://"};

// libpq messages end in a newline and may span lines; a Status is one line.
std::string OneLine(const char* text) {
  std::string line = text != nullptr ? text : "";
  while (!line.empty() && (line.back() == '\n' || line.back() == ' ')) line.pop_back();
  for (char& c : line) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  return line;
}

// The scheme's length when `url` starts with one libpq takes as a URI, else 0.
std::size_t SchemeLength(const std::string& url) {
  for (std::string_view scheme : kSchemes) {
    if (url.compare(0, scheme.size(), scheme) == 0) return scheme.size();
  }
  return 0;
}

// The password in the URI's userinfo, as written (percent-encoded or not),
// or "" when there is none. libpq ends the userinfo at the first '@' before
// the first '/', and so does this.
std::string UserinfoPassword(const std::string& url) {
  const std::size_t start = SchemeLength(url);
  if (start == 0) return "";
  const std::size_t end = url.find_first_of("@/", start);
  if (end == std::string::npos || url[end] != '@') return "";
  const std::size_t colon = url.find(':', start);
  if (colon == std::string::npos || colon > end) return "";
  return url.substr(colon + 1, end - colon - 1);
}

// Replaces every occurrence of `secret` in `text` (when not empty).
std::string Redacted(std::string text, const std::string& secret) {
  if (secret.empty()) return text;
  for (std::size_t at = text.find(secret); at != std::string::npos; at = text.find(secret, at)) {
    text.replace(at, secret.size(), "***");
  }
  return text;
}

// libpq's parsed values by keyword, freed with the options.
class ParsedOptions {
 public:
  explicit ParsedOptions(PQconninfoOption* options) : options_(options) {}
  ~ParsedOptions() { PQconninfoFree(options_); }
  ParsedOptions(const ParsedOptions&) = delete;
  ParsedOptions& operator=(const ParsedOptions&) = delete;
  std::string Value(const char* keyword) const {
    for (const PQconninfoOption* option = options_; option->keyword != nullptr; ++option) {
      if (std::strcmp(option->keyword, keyword) == 0 && option->val != nullptr) return option->val;
    }
    return "";
  }

 private:
  PQconninfoOption* options_;
};

void DiscardNotice(void*, const char*) {}

}  // namespace

std::string WithoutPassword(const std::string& url) {
  std::string stripped = url;
  const std::size_t start = SchemeLength(url);
  if (start > 0) {
    const std::size_t end = url.find_first_of("@/", start);
    if (end != std::string::npos && url[end] == '@') {
      const std::size_t colon = url.find(':', start);
      if (colon < end) stripped = url.substr(0, colon) + url.substr(end);
    }
  }
  const std::size_t query = stripped.find('?', SchemeLength(stripped));
  if (query == std::string::npos) return stripped;
  std::string kept;
  std::size_t begin = query + 1;
  while (begin <= stripped.size()) {
    std::size_t end = stripped.find('&', begin);
    if (end == std::string::npos) end = stripped.size();
    const std::string parameter = stripped.substr(begin, end - begin);
    if (parameter.rfind("password=", 0) != 0 && !parameter.empty()) {
      kept += (kept.empty() ? "" : "&") + parameter;
    }
    begin = end + 1;
  }
  return stripped.substr(0, query) + (kept.empty() ? "" : "?" + kept);
}

StatusOr<PostgresSettings> ParsePostgresUrl(const std::string& url) {
  if (SchemeLength(url) == 0) {
    return Status::Invalid("", "a PostgreSQL store is named by a postgresql:// or postgres:// URL");
  }
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(url.c_str(), &error);
  if (options == nullptr) {
    std::string message = error != nullptr ? OneLine(error) : "out of memory";
    PQfreemem(error);
    return Status::Invalid("", "malformed PostgreSQL URL " + WithoutPassword(url) + ": " +
                                   Redacted(message, UserinfoPassword(url)));
  }
  const ParsedOptions parsed(options);
  PostgresSettings settings;
  settings.url = url;
  settings.location = WithoutPassword(url);
  std::string host = parsed.Value("host");
  if (host.empty()) host = parsed.Value("hostaddr");
  if (host.empty()) host = "the local socket";
  std::string port = parsed.Value("port");
  if (port.empty()) port = "5432";
  std::string database = parsed.Value("dbname");
  if (database.empty()) database = parsed.Value("user");
  settings.server = "PostgreSQL at " + host + ":" + port + "/" + database;
  return settings;
}

StatusCode PostgresErrorCode(std::string_view sqlstate) {
  if (sqlstate.size() != 5 || sqlstate.substr(0, 2) == "08") return StatusCode::kUnavailable;
  static constexpr std::string_view kPassing[] = {
      "57P01",  // admin_shutdown: the server is shutting down (or restarting)
      "57P02",  // crash_shutdown
      "57P03",  // cannot_connect_now: the server is starting
      "57014",  // query_canceled: statement_timeout
      "55P03",  // lock_not_available: lock_timeout
      "40001",  // serialization_failure
      "40P01",  // deadlock_detected
      "53300",  // too_many_connections
      "53200",  // out_of_memory
      "25P03",  // idle_in_transaction_session_timeout
      "57P05",  // idle_session_timeout
      "25006",  // read_only_sql_transaction: a standby, or a primary demoted by a failover
      "53000",  // insufficient_resources
      "53400",  // configuration_limit_exceeded
  };
  for (std::string_view passing : kPassing) {
    if (sqlstate == passing) return StatusCode::kUnavailable;
  }
  if (sqlstate == "53100") return StatusCode::kInsufficientStorage;  // disk_full
  // system_error, io_error, undefined_file, duplicate_file: the server's
  // machine failed it, not the request (SQLite's I/O errors are the same).
  if (sqlstate.substr(0, 2) == "58") return StatusCode::kUnavailable;
  // character_not_in_repertoire, untranslatable_character: a NUL byte or
  // bytes that are not UTF-8 in a text value.
  if (sqlstate == "22021" || sqlstate == "22P05") return StatusCode::kInvalidArgument;
  return StatusCode::kInternal;
}

// ---- PgParam ------------------------------------------------------------------------

PgParam PgParam::Text(std::string_view value) { return PgParam(kPgTextOid, std::string(value), false); }

PgParam PgParam::Int64(std::int64_t value) {
  std::string bytes(8, '\0');
  const auto bits = static_cast<std::uint64_t>(value);
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((bits >> (56 - 8 * i)) & 0xff);
  return PgParam(kPgInt8Oid, std::move(bytes), false);
}

PgParam PgParam::Int32(std::int32_t value) {
  std::string bytes(4, '\0');
  const auto bits = static_cast<std::uint32_t>(value);
  for (int i = 0; i < 4; ++i) bytes[i] = static_cast<char>((bits >> (24 - 8 * i)) & 0xff);
  return PgParam(kPgInt4Oid, std::move(bytes), false);
}

PgParam PgParam::Bytes(std::vector<unsigned char> value) {
  return PgParam(kPgByteaOid, std::string(value.begin(), value.end()), false);
}

PgParam PgParam::Null(unsigned int type) { return PgParam(type, std::string(), true); }

// ---- PgResult -----------------------------------------------------------------------

PgResult::PgResult(PGresult* result) : result_(result) {}
PgResult::PgResult(PgResult&& other) noexcept : result_(std::exchange(other.result_, nullptr)) {}
PgResult& PgResult::operator=(PgResult&& other) noexcept {
  if (this != &other) {
    PQclear(result_);
    result_ = std::exchange(other.result_, nullptr);
  }
  return *this;
}
PgResult::~PgResult() { PQclear(result_); }

int PgResult::rows() const { return result_ != nullptr ? PQntuples(result_) : 0; }

bool PgResult::IsNull(int row, int column) const { return PQgetisnull(result_, row, column) != 0; }

std::span<const unsigned char> PgResult::Bytes(int row, int column) const {
  const char* value = PQgetvalue(result_, row, column);
  const int length = PQgetlength(result_, row, column);
  return {reinterpret_cast<const unsigned char*>(value), static_cast<std::size_t>(length)};
}

std::string PgResult::Text(int row, int column) const {
  return std::string(PQgetvalue(result_, row, column), static_cast<std::size_t>(PQgetlength(result_, row, column)));
}

StatusOr<std::int64_t> PgResult::Int64(int row, int column) const {
  const std::span<const unsigned char> bytes = Bytes(row, column);
  if (bytes.size() != 8 || IsNull(row, column)) {
    return Status(StatusCode::kInternal, "PostgreSQL returned " + std::to_string(bytes.size()) +
                                             " bytes for a bigint column (column " + std::to_string(column) + ")");
  }
  std::uint64_t bits = 0;
  for (unsigned char byte : bytes) bits = (bits << 8) | byte;
  return static_cast<std::int64_t>(bits);
}

StatusOr<bool> PgResult::Bool(int row, int column) const {
  const std::span<const unsigned char> bytes = Bytes(row, column);
  if (bytes.size() != 1 || IsNull(row, column)) {
    return Status(StatusCode::kInternal, "PostgreSQL returned " + std::to_string(bytes.size()) +
                                             " bytes for a boolean column (column " + std::to_string(column) + ")");
  }
  return bytes[0] != 0;
}

// ---- PostgresConnection -----------------------------------------------------------------

StatusOr<std::unique_ptr<PostgresConnection>> PostgresConnection::Connect(const PostgresSettings& settings) {
  // Entries before dbname are defaults the URL may override; entries after
  // it are imposed (libpq takes the last value of a repeated keyword).
  // client_encoding is imposed: the store's text is UTF-8 bytes, stored as
  // they are, so the server must not convert them.
  const char* keywords[] = {"connect_timeout", "keepalives",     "keepalives_idle", "keepalives_interval",
                            "keepalives_count", "application_name", "dbname",       "client_encoding",
                            nullptr};
  const char* values[] = {"5", "1", "5", "2", "2", "drcd", settings.url.c_str(), "UTF8", nullptr};
  PGconn* connection = PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
  if (connection == nullptr) return Status(StatusCode::kUnavailable, "out of memory");
  if (PQstatus(connection) != CONNECTION_OK) {
    const std::string message = OneLine(PQerrorMessage(connection));
    PQfinish(connection);
    return Status(StatusCode::kUnavailable, "cannot connect to " + settings.server + ": " +
                                                Redacted(message, UserinfoPassword(settings.url)));
  }
  // Warnings (an advisory unlock of a lock not held) are expected answers,
  // not something to print on the daemon's stderr.
  PQsetNoticeProcessor(connection, DiscardNotice, nullptr);
  std::unique_ptr<PostgresConnection> opened(new PostgresConnection(connection, settings.server));
  // The server's side of the keepalives: libpq's only probe from drcd's
  // end, and a backend blocked reading from a replica whose machine
  // vanished (power, a partition) would otherwise hold that replica's
  // advisory locks and row locks for the kernel's default of two hours.
  // A claim stays idle in its transaction while its run computes: a
  // server-wide idle_in_transaction_session_timeout must not end it.
  const std::string session = "SET statement_timeout = " + std::to_string(settings.statement_timeout.count()) +
                              "; SET tcp_keepalives_idle = 5; SET tcp_keepalives_interval = 2"
                              "; SET tcp_keepalives_count = 2; SET tcp_user_timeout = 10000"
                              "; SET idle_in_transaction_session_timeout = 0" +
                              (settings.synchronous_commit_off ? "; SET synchronous_commit = off" : "");
  PGresult* result = PQexec(connection, session.c_str());
  if (PQresultStatus(result) != PGRES_COMMAND_OK) return opened->Failure("session settings", result);
  PQclear(result);
  return opened;
}

PostgresConnection::~PostgresConnection() { PQfinish(connection_); }

Status PostgresConnection::Failure(const std::string& what, PGresult* result) {
  const char* sqlstate = result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  last_sqlstate_ = sqlstate != nullptr ? sqlstate : "";
  const char* primary = result != nullptr ? PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY) : nullptr;
  std::string message = primary != nullptr ? OneLine(primary) : OneLine(PQerrorMessage(connection_));
  PQclear(result);
  const StatusCode code = broken() ? StatusCode::kUnavailable : PostgresErrorCode(last_sqlstate_);
  if (!last_sqlstate_.empty()) message += " (SQLSTATE " + last_sqlstate_ + ")";
  return Status(code, server_ + ": " + what + ": " + message);
}

StatusOr<PgResult> PostgresConnection::Exec(const char* sql, std::initializer_list<PgParam> params) {
  std::vector<unsigned int> types;
  std::vector<const char*> values;
  std::vector<int> lengths;
  std::vector<int> formats;
  for (const PgParam& param : params) {
    types.push_back(param.type());
    values.push_back(param.is_null() ? nullptr : param.bytes().data());
    lengths.push_back(static_cast<int>(param.bytes().size()));
    formats.push_back(1);
  }
  PGresult* result = PQexecParams(connection_, sql, static_cast<int>(types.size()), types.data(), values.data(),
                                  lengths.data(), formats.data(), /*resultFormat=*/1);
  const ExecStatusType status = PQresultStatus(result);
  if (result == nullptr || (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK)) {
    // The statement's beginning tells a log reader which step failed.
    std::string what(sql, strnlen(sql, 48));
    for (char& c : what) {
      if (c == '\n') c = ' ';
    }
    return Failure(what + (std::strlen(sql) > 48 ? "..." : ""), result);
  }
  last_sqlstate_.clear();
  return PgResult(result);
}

Status PostgresConnection::Run(const char* sql, std::initializer_list<PgParam> params) {
  StatusOr<PgResult> result = Exec(sql, params);
  return result.ok() ? Status() : result.status();
}

bool PostgresConnection::broken() const { return PQstatus(connection_) == CONNECTION_BAD; }

bool PostgresConnection::in_transaction() const {
  const PGTransactionStatusType status = PQtransactionStatus(connection_);
  return status == PQTRANS_INTRANS || status == PQTRANS_INERROR || status == PQTRANS_ACTIVE;
}

}  // namespace drc::store
