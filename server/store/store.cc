#include "server/store/store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <filesystem>
#include <new>
#include <optional>
#include <utility>

#include "server/store/data_dir_lock.h"
#include "server/store/double_blob.h"
#include "server/store/random_id.h"
#include "server/store/sqlite_handle.h"
#include "server/store/store_schema.h"

namespace drc::store {

// Every statement the store runs, compiled once at Open (SQLite reprepares
// them by itself if the schema ever changes under them).
struct PreparedStatements {
  SqliteStatement begin;
  SqliteStatement commit;
  SqliteStatement rollback;

  SqliteStatement insert_controller;
  SqliteStatement insert_state;
  SqliteStatement select_controller;
  SqliteStatement select_controller_owner;
  SqliteStatement select_all_controllers;
  SqliteStatement list_controllers;
  SqliteStatement update_state;
  SqliteStatement select_revision;
  SqliteStatement delete_controller;
  SqliteStatement count_controllers;
  SqliteStatement select_answer;
  SqliteStatement insert_answer;
  SqliteStatement forget_old_answers;

  SqliteStatement insert_experiment;
  SqliteStatement select_experiment;
  SqliteStatement select_owned_experiment;
  SqliteStatement list_experiments;
  SqliteStatement select_interrupted;
  SqliteStatement update_progress;
  SqliteStatement insert_run;
  SqliteStatement count_runs;
  SqliteStatement select_runs;
  SqliteStatement finish_experiment;
  SqliteStatement count_queued_runs;
};

namespace {

// How long a statement waits for a lock held by another connection. Only
// outside tools (sqlite3 CLI, backups) can hold one, since DataDirLock keeps
// other stores away; waiting a little beats failing a step.
constexpr int kBusyTimeoutMs = 5000;

constexpr const char* kControllerColumns =
    "c.id, c.owner, c.spec_json, c.scenario_rows, c.scenario_cols, c.scenarios, c.created_unix_ms, "
    "s.step, s.nominal, s.plan, s.revision "
    "FROM controllers AS c JOIN controller_states AS s ON s.controller_id = c.id ";

constexpr const char* kExperimentColumns =
    "id, owner, spec_json, status, runs_total, runs_done, result_json, error, created_unix_ms, updated_unix_ms "
    "FROM experiments ";

std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Status ControllerNotFound(const std::string& id) {
  return Status(StatusCode::kNotFound, "controller " + id + " not found");
}

Status ExperimentNotFound(const std::string& id) {
  return Status(StatusCode::kNotFound, "experiment " + id + " not found");
}

// Prefixes a failure about the database file with its path, so that an
// operator reading the log knows which file to look at.
Status AboutFile(const Status& status, const std::string& path) {
  if (status.ok()) return status;
  return Status(status.code(), "store " + path + ": " + status.message(), status.field());
}

std::optional<ExperimentStatus> ParseExperimentStatus(const std::string& name) {
  for (ExperimentStatus status : {ExperimentStatus::kQueued, ExperimentStatus::kRunning, ExperimentStatus::kDone,
                                  ExperimentStatus::kFailed, ExperimentStatus::kCancelled}) {
    if (name == ExperimentStatusName(status)) return status;
  }
  return std::nullopt;
}

Status ValidateState(const ControllerStateRecord& state, const std::string& prefix) {
  if (state.step < 0) return Status::Invalid(prefix + "/step", "must be >= 0");
  DRC_RETURN_IF_ERROR(CheckFinite(state.nominal, prefix + "/nominal"));
  if (!state.has_plan && !state.plan.empty()) {
    return Status::Invalid(prefix + "/plan", "must be empty when has_plan is false");
  }
  return CheckFinite(state.plan, prefix + "/plan");
}

bool ShapeMatches(std::int64_t rows, std::int64_t cols, std::size_t size) {
  if (rows < 0 || cols < 0) return false;
  if (rows == 0 || cols == 0) return size == 0;
  const auto columns = static_cast<std::uint64_t>(cols);
  return size % columns == 0 && size / columns == static_cast<std::uint64_t>(rows);
}

// Reads one row's columns, keeping the first failure, so that a record is
// decoded in straight-line code and checked once at the end.
class RowReader {
 public:
  explicit RowReader(const SqliteStatement& statement) : statement_(statement) {}

  std::int64_t Int(int column) const { return statement_.ColumnInt64(column); }
  bool IsNull(int column) const { return statement_.ColumnIsNull(column); }

  std::string Text(int column) {
    if (!status_.ok()) return {};
    StatusOr<std::string> text = statement_.ColumnText(column);
    if (!text.ok()) {
      status_ = text.status();
      return {};
    }
    return std::move(*text);
  }

  std::vector<double> Doubles(int column, const std::string& what, std::optional<std::size_t> expected = {}) {
    if (!status_.ok()) return {};
    StatusOr<std::span<const unsigned char>> blob = statement_.ColumnBlob(column);
    if (!blob.ok()) {
      status_ = blob.status();
      return {};
    }
    StatusOr<std::vector<double>> values = DecodeDoubles(*blob, what, expected);
    if (!values.ok()) {
      status_ = values.status();
      return {};
    }
    return std::move(*values);
  }

  void Fail(Status status) {
    if (status_.ok()) status_ = std::move(status);
  }
  const Status& status() const { return status_; }

 private:
  const SqliteStatement& statement_;
  Status status_;
};

// Decodes a row selected with kControllerColumns.
StatusOr<ControllerRecord> ReadController(const SqliteStatement& statement) {
  RowReader row(statement);
  ControllerRecord record;
  record.id = row.Text(0);
  record.owner = row.Text(1);
  record.spec_json = row.Text(2);
  record.scenario_rows = row.Int(3);
  record.scenario_cols = row.Int(4);
  if (record.scenario_rows < 0 || record.scenario_cols < 0) {
    row.Fail(Status(StatusCode::kInternal, "corrupt store: negative scenario shape of controller " + record.id));
  } else {
    // The schema's CHECK already ties the length to the shape; checked again
    // because a damaged page can slip past CHECK constraints.
    record.scenarios = row.Doubles(5, "scenarios of controller " + record.id,
                                   static_cast<std::size_t>(record.scenario_rows * record.scenario_cols));
  }
  record.created_unix_ms = row.Int(6);
  record.state.step = row.Int(7);
  record.state.nominal = row.Doubles(8, "nominal state of controller " + record.id);
  record.state.has_plan = !row.IsNull(9);
  if (record.state.has_plan) record.state.plan = row.Doubles(9, "plan of controller " + record.id);
  record.state.revision = row.Int(10);
  if (!row.status().ok()) return row.status();
  return record;
}

// Decodes a row selected with kExperimentColumns.
StatusOr<ExperimentRecord> ReadExperiment(const SqliteStatement& statement) {
  RowReader row(statement);
  ExperimentRecord record;
  record.id = row.Text(0);
  record.owner = row.Text(1);
  record.spec_json = row.Text(2);
  const std::string status_name = row.Text(3);
  record.runs_total = row.Int(4);
  record.runs_done = row.Int(5);
  record.result_json = row.Text(6);
  record.error = row.Text(7);
  record.created_unix_ms = row.Int(8);
  record.updated_unix_ms = row.Int(9);
  if (!row.status().ok()) return row.status();
  std::optional<ExperimentStatus> status = ParseExperimentStatus(status_name);
  if (!status.has_value()) {
    return Status(StatusCode::kInternal,
                  "corrupt store: experiment " + record.id + " has status '" + status_name + "'");
  }
  record.status = *status;
  return record;
}

// Collects every row of a statement whose parameters are already bound.
template <typename Record, typename Reader>
StatusOr<std::vector<Record>> ReadAll(SqliteStatement& statement, Reader read) {
  std::vector<Record> records;
  while (true) {
    StatusOr<bool> row = statement.Step();
    if (!row.ok()) return row.status();
    if (!*row) return records;
    StatusOr<Record> record = read(statement);
    if (!record.ok()) return record.status();
    records.push_back(std::move(*record));
  }
}

// Steps a statement expected to return at most one row and decodes it;
// std::nullopt when there is none.
template <typename Record, typename Reader>
StatusOr<std::optional<Record>> ReadOne(SqliteStatement& statement, Reader read) {
  StatusOr<bool> row = statement.Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::optional<Record>();
  StatusOr<Record> record = read(statement);
  if (!record.ok()) return record.status();
  return std::optional<Record>(std::move(*record));
}

// A write transaction: BEGIN IMMEDIATE takes the write lock up front, so a
// transaction never fails half-way for want of it, and a read inside it
// (the revision check) sees what the write will replace. Rolls back unless
// committed, also during stack unwinding.
class WriteTransaction {
 public:
  WriteTransaction(SqliteDatabase& db, PreparedStatements& statements) : db_(db), statements_(statements) {}
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;

  ~WriteTransaction() {
    if (!db_.InAutocommit()) RollBack();
  }

  Status Begin() {
    // A previous rollback that failed can leave a transaction open; starting
    // clean is better than failing every later write with "within a transaction".
    if (!db_.InAutocommit()) RollBack();
    ScopedReset reset(statements_.begin);
    return statements_.begin.Run();
  }

  Status Commit() {
    ScopedReset reset(statements_.commit);
    return statements_.commit.Run();
  }

 private:
  // Its failure is not reported: the caller is already returning the error
  // that led here, and Begin retries the rollback.
  void RollBack() {
    ScopedReset reset(statements_.rollback);
    (void)statements_.rollback.Run();
  }

  SqliteDatabase& db_;
  PreparedStatements& statements_;
};

// Runs a statement of one integer column bound to `owner` (a count or sum).
StatusOr<std::int64_t> CountOf(SqliteStatement& statement, const std::string& owner) {
  ScopedReset reset(statement);
  DRC_RETURN_IF_ERROR(statement.BindText(1, owner));
  StatusOr<bool> row = statement.Step();
  if (!row.ok()) return row.status();
  if (!*row) return Status(StatusCode::kInternal, "an aggregate query returned no row");
  return statement.ColumnInt64(0);
}

// kQuotaExceeded when `owned` controllers reach `limit` (0: no limit).
Status ControllerQuotaStatus(std::int64_t owned, std::int64_t limit) {
  if (limit <= 0 || owned < limit) return Status();
  return Status(StatusCode::kQuotaExceeded,
                "the quota of " + std::to_string(limit) + " controllers per token is used up; delete one first");
}

// kInvalidArgument when `runs` alone exceed `limit`, kQuotaExceeded when
// `queued` plus `runs` do (0: no limit).
Status RunQuotaStatus(std::int64_t queued, std::int64_t runs, std::int64_t limit) {
  if (limit <= 0) return Status();
  if (runs > limit) {
    return Status::Invalid("/runs", "must be at most " + std::to_string(limit) + " (the queued runs a token may have)");
  }
  if (queued + runs <= limit) return Status();
  return Status(StatusCode::kQuotaExceeded,
                "the token has " + std::to_string(queued) + " queued experiment runs; " + std::to_string(runs) +
                    " more would exceed its quota of " + std::to_string(limit) + "; wait for them or cancel some",
                "/runs");
}

Status FsyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Status(StatusCode::kInternal, "cannot open data dir " + dir + ": " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int fsync_errno = errno;
  ::close(fd);
  if (rc != 0) {
    return Status(StatusCode::kInternal, "cannot fsync data dir " + dir + ": " + std::strerror(fsync_errno));
  }
  return Status();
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
      {&s.insert_controller,
       "INSERT INTO controllers (id, owner, spec_json, scenario_rows, scenario_cols, scenarios, created_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"},
      {&s.insert_state,
       "INSERT INTO controller_states (controller_id, step, nominal, plan, revision, updated_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, 1, ?5)"},
      {&s.select_controller, controller_select + "WHERE c.id = ?1 AND c.owner = ?2"},
      {&s.select_controller_owner, "SELECT owner FROM controllers WHERE id = ?1"},
      {&s.select_all_controllers, controller_select + "ORDER BY c.created_unix_ms, c.id"},
      {&s.list_controllers,
       "SELECT c.id, c.spec_json, c.scenario_rows, c.scenario_cols, s.step, s.revision, c.created_unix_ms "
       "FROM controllers AS c JOIN controller_states AS s ON s.controller_id = c.id "
       "WHERE c.owner = ?1 ORDER BY c.created_unix_ms, c.id"},
      {&s.update_state,
       "UPDATE controller_states SET step = ?3, nominal = ?4, plan = ?5, revision = revision + 1, "
       "updated_unix_ms = ?6 "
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

}  // namespace

const char* ExperimentStatusName(ExperimentStatus status) {
  switch (status) {
    case ExperimentStatus::kQueued: return "queued";
    case ExperimentStatus::kRunning: return "running";
    case ExperimentStatus::kDone: return "done";
    case ExperimentStatus::kFailed: return "failed";
    case ExperimentStatus::kCancelled: return "cancelled";
  }
  return "unknown";
}

bool IsTerminal(ExperimentStatus status) {
  return status == ExperimentStatus::kDone || status == ExperimentStatus::kFailed ||
         status == ExperimentStatus::kCancelled;
}

// ---- Open / close ---------------------------------------------------------------

Store::Store(std::string data_dir, std::unique_ptr<DataDirLock> lock, std::unique_ptr<SqliteDatabase> db,
             std::unique_ptr<PreparedStatements> statements)
    : data_dir_(std::move(data_dir)),
      lock_(std::move(lock)),
      db_(std::move(db)),
      statements_(std::move(statements)) {}

Store::~Store() = default;

StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& data_dir, const StoreOptions& options) {
  if (data_dir.empty()) return Status::Invalid("", "the data dir must not be empty");
  try {
    std::error_code error;
    std::filesystem::create_directories(data_dir, error);
    if (error) return Status(StatusCode::kInternal, "cannot create data dir " + data_dir + ": " + error.message());
    if (!std::filesystem::is_directory(data_dir, error)) {
      return Status(StatusCode::kInternal, "data dir " + data_dir + " is not a directory");
    }

    StatusOr<DataDirLock> lock = DataDirLock::Acquire(data_dir);
    if (!lock.ok()) return lock.status();

    const std::string path = data_dir + "/" + kDatabaseFileName;
    StatusOr<SqliteDatabase> opened = SqliteDatabase::Open(path);
    if (!opened.ok()) return AboutFile(opened.status(), path);
    auto db = std::make_unique<SqliteDatabase>(std::move(*opened));
    DRC_RETURN_IF_ERROR(AboutFile(db->SetBusyTimeout(kBusyTimeoutMs), path));

    // The first statement that reads the file: a non-SQLite file fails here
    // ("file is not a database").
    StatusOr<std::string> journal_mode = db->QueryText("PRAGMA journal_mode = WAL");
    if (!journal_mode.ok()) return AboutFile(journal_mode.status(), path);
    if (*journal_mode != "wal") {
      return Status(StatusCode::kInternal,
                    "store " + path + ": SQLite refused WAL mode (journal_mode is '" + *journal_mode +
                        "'; is the data dir on a network file system?)");
    }
    // FULL, not NORMAL: in WAL mode NORMAL already survives kill -9 (the WAL
    // is in the page cache), but it skips the fsync at each commit, so after
    // a power loss or kernel panic the last commits can vanish. A step's
    // answer is a promise the client acts on (it applies u to its plant), so
    // the commit must be on the disk before the answer leaves; FULL fsyncs
    // the WAL at every commit.
    DRC_RETURN_IF_ERROR(AboutFile(db->Execute("PRAGMA synchronous = FULL"), path));
    // Off by default in SQLite; the cascades from controllers to their state
    // and from experiments to their runs depend on it.
    DRC_RETURN_IF_ERROR(AboutFile(db->Execute("PRAGMA foreign_keys = ON"), path));
    for (const auto& [pragma, expected] : {std::pair{"PRAGMA synchronous", "2"}, std::pair{"PRAGMA foreign_keys", "1"}}) {
      StatusOr<std::string> value = db->QueryText(pragma);
      if (!value.ok()) return AboutFile(value.status(), path);
      if (*value != expected) {
        return Status(StatusCode::kInternal, "store " + path + ": " + pragma + " is " + *value + ", not " + expected);
      }
    }

    if (options.max_database_bytes < 0) return Status::Invalid("/max_database_bytes", "must be >= 0");
    if (options.max_database_bytes > 0) {
      StatusOr<std::string> page_size = db->QueryText("PRAGMA page_size");
      if (!page_size.ok()) return AboutFile(page_size.status(), path);
      const std::int64_t pages = std::max<std::int64_t>(1, options.max_database_bytes / std::stoll(*page_size));
      const std::string limit = "PRAGMA max_page_count = " + std::to_string(pages);
      DRC_RETURN_IF_ERROR(AboutFile(db->Execute(limit.c_str()), path));
    }

    DRC_RETURN_IF_ERROR(AboutFile(MigrateToLatest(*db), path));
    // A new database file (and its -wal) is a new directory entry; without
    // this a power loss right after the first open could lose the file.
    DRC_RETURN_IF_ERROR(FsyncDirectory(data_dir));

    auto statements = std::make_unique<PreparedStatements>();
    DRC_RETURN_IF_ERROR(AboutFile(PrepareAll(*db, *statements), path));
    return std::unique_ptr<Store>(new Store(data_dir, std::make_unique<DataDirLock>(std::move(*lock)), std::move(db),
                                            std::move(statements)));
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::kInternal, std::string("store open: ") + e.what());
  }
}

template <typename Body>
auto Store::Locked(Body&& body) -> decltype(body()) {
  try {
    std::lock_guard<std::mutex> guard(mutex_);
    return body();
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::kInternal, std::string("store: ") + e.what());
  }
}

// ---- Controllers ------------------------------------------------------------------

StatusOr<ControllerRecord> Store::CreateController(const ControllerRecord& draft,
                                                   std::int64_t max_controllers_of_owner) {
  if (!ShapeMatches(draft.scenario_rows, draft.scenario_cols, draft.scenarios.size())) {
    return Status::Invalid("/scenarios", "has " + std::to_string(draft.scenarios.size()) + " values, not " +
                                             std::to_string(draft.scenario_rows) + " rows x " +
                                             std::to_string(draft.scenario_cols) + " columns");
  }
  DRC_RETURN_IF_ERROR(CheckFinite(draft.scenarios, "/scenarios"));
  DRC_RETURN_IF_ERROR(ValidateState(draft.state, "/state"));
  return Locked([&]() -> StatusOr<ControllerRecord> {
    StatusOr<std::string> id = RandomHexId();
    if (!id.ok()) return id.status();
    ControllerRecord record = draft;
    record.id = std::move(*id);
    record.created_unix_ms = NowUnixMs();
    record.state.revision = 1;
    if (!record.state.has_plan) record.state.plan.clear();

    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    if (max_controllers_of_owner > 0) {
      StatusOr<std::int64_t> owned = CountOf(statements_->count_controllers, record.owner);
      if (!owned.ok()) return owned.status();
      DRC_RETURN_IF_ERROR(ControllerQuotaStatus(*owned, max_controllers_of_owner));
    }
    {
      SqliteStatement& insert = statements_->insert_controller;
      ScopedReset reset(insert);
      DRC_RETURN_IF_ERROR(insert.BindText(1, record.id));
      DRC_RETURN_IF_ERROR(insert.BindText(2, record.owner));
      DRC_RETURN_IF_ERROR(insert.BindText(3, record.spec_json));
      DRC_RETURN_IF_ERROR(insert.BindInt64(4, record.scenario_rows));
      DRC_RETURN_IF_ERROR(insert.BindInt64(5, record.scenario_cols));
      DRC_RETURN_IF_ERROR(insert.BindBlob(6, EncodeDoubles(record.scenarios)));
      DRC_RETURN_IF_ERROR(insert.BindInt64(7, record.created_unix_ms));
      // A repeated 128-bit random id is not expected in the life of the
      // universe; the primary key turns one into a kInternal failure rather
      // than a merge of two controllers.
      DRC_RETURN_IF_ERROR(insert.Run());
    }
    {
      SqliteStatement& insert = statements_->insert_state;
      ScopedReset reset(insert);
      DRC_RETURN_IF_ERROR(insert.BindText(1, record.id));
      DRC_RETURN_IF_ERROR(insert.BindInt64(2, record.state.step));
      DRC_RETURN_IF_ERROR(insert.BindBlob(3, EncodeDoubles(record.state.nominal)));
      if (record.state.has_plan) {
        DRC_RETURN_IF_ERROR(insert.BindBlob(4, EncodeDoubles(record.state.plan)));
      } else {
        DRC_RETURN_IF_ERROR(insert.BindNull(4));
      }
      DRC_RETURN_IF_ERROR(insert.BindInt64(5, record.created_unix_ms));
      DRC_RETURN_IF_ERROR(insert.Run());
    }
    DRC_RETURN_IF_ERROR(transaction.Commit());
    return record;
  });
}

StatusOr<std::int64_t> Store::CountControllers(const std::string& owner) {
  return Locked([&]() { return CountOf(statements_->count_controllers, owner); });
}

Status Store::CheckControllerQuota(const std::string& owner, std::int64_t max_controllers_of_owner) {
  if (max_controllers_of_owner <= 0) return Status();
  StatusOr<std::int64_t> owned = CountControllers(owner);
  if (!owned.ok()) return owned.status();
  return ControllerQuotaStatus(*owned, max_controllers_of_owner);
}

StatusOr<ControllerRecord> Store::GetController(const std::string& id, const std::string& owner) {
  return Locked([&]() -> StatusOr<ControllerRecord> {
    SqliteStatement& select = statements_->select_controller;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    DRC_RETURN_IF_ERROR(select.BindText(2, owner));
    StatusOr<std::optional<ControllerRecord>> record = ReadOne<ControllerRecord>(select, ReadController);
    if (!record.ok()) return record.status();
    if (!record->has_value()) return ControllerNotFound(id);
    return std::move(**record);
  });
}

StatusOr<std::string> Store::ControllerOwner(const std::string& id) {
  return Locked([&]() -> StatusOr<std::string> {
    SqliteStatement& select = statements_->select_controller_owner;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    StatusOr<std::optional<std::string>> owner =
        ReadOne<std::string>(select, [](const SqliteStatement& statement) -> StatusOr<std::string> {
          return RowReader(statement).Text(0);
        });
    if (!owner.ok()) return owner.status();
    if (!owner->has_value()) return ControllerNotFound(id);
    return std::move(**owner);
  });
}

StatusOr<std::vector<ControllerSummary>> Store::ListControllers(const std::string& owner) {
  return Locked([&]() -> StatusOr<std::vector<ControllerSummary>> {
    SqliteStatement& list = statements_->list_controllers;
    ScopedReset reset(list);
    DRC_RETURN_IF_ERROR(list.BindText(1, owner));
    return ReadAll<ControllerSummary>(list, [](const SqliteStatement& statement) -> StatusOr<ControllerSummary> {
      RowReader row(statement);
      ControllerSummary summary;
      summary.id = row.Text(0);
      summary.spec_json = row.Text(1);
      summary.scenario_rows = row.Int(2);
      summary.scenario_cols = row.Int(3);
      summary.step = row.Int(4);
      summary.revision = row.Int(5);
      summary.created_unix_ms = row.Int(6);
      if (!row.status().ok()) return row.status();
      return summary;
    });
  });
}

StatusOr<std::vector<ControllerRecord>> Store::AllControllers() {
  return Locked([&]() -> StatusOr<std::vector<ControllerRecord>> {
    SqliteStatement& select = statements_->select_all_controllers;
    ScopedReset reset(select);
    return ReadAll<ControllerRecord>(select, ReadController);
  });
}

StatusOr<std::int64_t> Store::UpdateControllerState(const std::string& id, const std::string& owner,
                                                    std::int64_t expected_revision,
                                                    const ControllerStateRecord& new_state,
                                                    const StoredAnswer* answer) {
  DRC_RETURN_IF_ERROR(ValidateState(new_state, ""));
  if (answer != nullptr && (answer->key.empty() || answer->key.size() > 64)) {
    return Status::Invalid("/key", "must be 1 to 64 characters");
  }
  return Locked([&]() -> StatusOr<std::int64_t> {
    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    std::optional<std::int64_t> new_revision;
    {
      SqliteStatement& update = statements_->update_state;
      ScopedReset reset(update);
      DRC_RETURN_IF_ERROR(update.BindText(1, id));
      DRC_RETURN_IF_ERROR(update.BindInt64(2, expected_revision));
      DRC_RETURN_IF_ERROR(update.BindInt64(3, new_state.step));
      DRC_RETURN_IF_ERROR(update.BindBlob(4, EncodeDoubles(new_state.nominal)));
      if (new_state.has_plan) {
        DRC_RETURN_IF_ERROR(update.BindBlob(5, EncodeDoubles(new_state.plan)));
      } else {
        DRC_RETURN_IF_ERROR(update.BindNull(5));
      }
      DRC_RETURN_IF_ERROR(update.BindInt64(6, NowUnixMs()));
      DRC_RETURN_IF_ERROR(update.BindText(7, owner));
      StatusOr<bool> row = update.Step();
      if (!row.ok()) return row.status();
      if (*row) new_revision = update.ColumnInt64(0);
      // Step to SQLITE_DONE so that the statement has finished before COMMIT.
      while (*row) {
        row = update.Step();
        if (!row.ok()) return row.status();
      }
    }
    if (!new_revision.has_value()) {
      // Nothing matched: the controller is missing (or another owner's), or
      // its revision moved. Tell which, inside the same transaction.
      SqliteStatement& select = statements_->select_revision;
      ScopedReset reset(select);
      DRC_RETURN_IF_ERROR(select.BindText(1, id));
      DRC_RETURN_IF_ERROR(select.BindText(2, owner));
      StatusOr<bool> row = select.Step();
      if (!row.ok()) return row.status();
      if (!*row) return ControllerNotFound(id);
      return Status(StatusCode::kAborted, "revision conflict on controller " + id + ": expected revision " +
                                               std::to_string(expected_revision) + ", stored " +
                                               std::to_string(select.ColumnInt64(0)) +
                                               " (two steps of one controller interleaved)");
    }
    if (answer != nullptr) {
      {
        SqliteStatement& insert = statements_->insert_answer;
        ScopedReset reset(insert);
        DRC_RETURN_IF_ERROR(insert.BindText(1, id));
        DRC_RETURN_IF_ERROR(insert.BindText(2, answer->key));
        DRC_RETURN_IF_ERROR(insert.BindText(3, answer->request_digest));
        DRC_RETURN_IF_ERROR(insert.BindText(4, answer->answer_json));
        DRC_RETURN_IF_ERROR(insert.BindInt64(5, *new_revision));
        DRC_RETURN_IF_ERROR(insert.Run());
      }
      SqliteStatement& forget = statements_->forget_old_answers;
      ScopedReset reset(forget);
      DRC_RETURN_IF_ERROR(forget.BindText(1, id));
      DRC_RETURN_IF_ERROR(forget.BindInt64(2, kAnswersKeptPerController));
      DRC_RETURN_IF_ERROR(forget.Run());
    }
    DRC_RETURN_IF_ERROR(transaction.Commit());
    return *new_revision;
  });
}

StatusOr<std::optional<StoredAnswer>> Store::FindAnswer(const std::string& id, const std::string& owner,
                                                        const std::string& key) {
  return Locked([&]() -> StatusOr<std::optional<StoredAnswer>> {
    {
      SqliteStatement& select = statements_->select_answer;
      ScopedReset reset(select);
      DRC_RETURN_IF_ERROR(select.BindText(1, id));
      DRC_RETURN_IF_ERROR(select.BindText(2, owner));
      DRC_RETURN_IF_ERROR(select.BindText(3, key));
      StatusOr<std::optional<StoredAnswer>> found =
          ReadOne<StoredAnswer>(select, [&key](const SqliteStatement& statement) -> StatusOr<StoredAnswer> {
            RowReader row(statement);
            StoredAnswer answer{key, row.Text(0), row.Text(1)};
            if (!row.status().ok()) return row.status();
            return answer;
          });
      if (!found.ok() || found->has_value()) return found;
    }
    // No answer: tell a missing controller from a key never stored.
    SqliteStatement& owned = statements_->select_revision;
    ScopedReset reset(owned);
    DRC_RETURN_IF_ERROR(owned.BindText(1, id));
    DRC_RETURN_IF_ERROR(owned.BindText(2, owner));
    StatusOr<bool> row = owned.Step();
    if (!row.ok()) return row.status();
    if (!*row) return ControllerNotFound(id);
    return std::optional<StoredAnswer>();
  });
}

Status Store::DeleteController(const std::string& id, const std::string& owner) {
  return Locked([&]() -> Status {
    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    {
      SqliteStatement& remove = statements_->delete_controller;
      ScopedReset reset(remove);
      DRC_RETURN_IF_ERROR(remove.BindText(1, id));
      DRC_RETURN_IF_ERROR(remove.BindText(2, owner));
      DRC_RETURN_IF_ERROR(remove.Run());
    }
    if (db_->Changes() == 0) return ControllerNotFound(id);
    return transaction.Commit();
  });
}

// ---- Experiments ------------------------------------------------------------------

StatusOr<ExperimentRecord> Store::CreateExperiment(const std::string& owner, const std::string& spec_json,
                                                   std::int64_t runs_total, std::int64_t max_queued_runs_of_owner) {
  if (runs_total < 0) return Status::Invalid("/runs", "must be >= 0");
  DRC_RETURN_IF_ERROR(RunQuotaStatus(0, runs_total, max_queued_runs_of_owner));
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    StatusOr<std::string> id = RandomHexId();
    if (!id.ok()) return id.status();
    ExperimentRecord record;
    record.id = std::move(*id);
    record.owner = owner;
    record.spec_json = spec_json;
    record.status = ExperimentStatus::kQueued;
    record.runs_total = runs_total;
    record.created_unix_ms = NowUnixMs();
    record.updated_unix_ms = record.created_unix_ms;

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

StatusOr<std::int64_t> Store::QueuedExperimentRuns(const std::string& owner) {
  return Locked([&]() { return CountOf(statements_->count_queued_runs, owner); });
}

Status Store::CheckExperimentRunQuota(const std::string& owner, std::int64_t runs_total,
                                      std::int64_t max_queued_runs_of_owner) {
  if (max_queued_runs_of_owner <= 0) return Status();
  DRC_RETURN_IF_ERROR(RunQuotaStatus(0, runs_total, max_queued_runs_of_owner));
  StatusOr<std::int64_t> queued = QueuedExperimentRuns(owner);
  if (!queued.ok()) return queued.status();
  return RunQuotaStatus(*queued, runs_total, max_queued_runs_of_owner);
}

StatusOr<ExperimentRecord> Store::ExperimentById(const std::string& id) {
  SqliteStatement& select = statements_->select_experiment;
  ScopedReset reset(select);
  DRC_RETURN_IF_ERROR(select.BindText(1, id));
  StatusOr<std::optional<ExperimentRecord>> record = ReadOne<ExperimentRecord>(select, ReadExperiment);
  if (!record.ok()) return record.status();
  if (!record->has_value()) return ExperimentNotFound(id);
  return std::move(**record);
}

StatusOr<ExperimentRecord> Store::GetExperiment(const std::string& id, const std::string& owner) {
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

StatusOr<std::vector<ExperimentRecord>> Store::ListExperiments(const std::string& owner) {
  return Locked([&]() -> StatusOr<std::vector<ExperimentRecord>> {
    SqliteStatement& list = statements_->list_experiments;
    ScopedReset reset(list);
    DRC_RETURN_IF_ERROR(list.BindText(1, owner));
    return ReadAll<ExperimentRecord>(list, ReadExperiment);
  });
}

StatusOr<ExperimentRecord> Store::UpdateExperimentProgress(const std::string& id,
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

StatusOr<ExperimentRecord> Store::AppendExperimentRun(const std::string& id, std::int64_t run_index,
                                                      const std::string& run_json) {
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    StatusOr<ExperimentRecord> before = ExperimentById(id);
    if (!before.ok() || IsTerminal(before->status)) return before;
    if (run_index < 0 || run_index >= before->runs_total) {
      return Status::Invalid("/run_index", "must be in [0, " + std::to_string(before->runs_total) + ")");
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
          return Status::Invalid("/run_index", "run " + std::to_string(run_index) + " of experiment " + id +
                                                   " is already recorded");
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

StatusOr<std::vector<ExperimentRunRecord>> Store::ExperimentRuns(const std::string& id) {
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

StatusOr<ExperimentRecord> Store::FinishLocked(const std::string& id, ExperimentStatus status,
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

StatusOr<ExperimentRecord> Store::FinishExperiment(const std::string& id, ExperimentStatus status,
                                                   const std::string& result_json, const std::string& error) {
  if (!IsTerminal(status)) return Status::Invalid("/status", "must be done, failed or cancelled");
  return Locked([&]() { return FinishLocked(id, status, result_json, error); });
}

StatusOr<ExperimentRecord> Store::CancelExperiment(const std::string& id, const std::string& owner) {
  return Locked([&]() -> StatusOr<ExperimentRecord> {
    // The owner check and the cancel need not share a transaction: an
    // experiment never changes owner and is never deleted.
    StatusOr<ExperimentRecord> owned = ExperimentById(id);
    if (!owned.ok()) return owned.status();
    if (owned->owner != owner) return ExperimentNotFound(id);
    return FinishLocked(id, ExperimentStatus::kCancelled, owned->result_json, "");
  });
}

StatusOr<std::vector<ExperimentRecord>> Store::InterruptedExperiments() {
  return Locked([&]() -> StatusOr<std::vector<ExperimentRecord>> {
    SqliteStatement& select = statements_->select_interrupted;
    ScopedReset reset(select);
    return ReadAll<ExperimentRecord>(select, ReadExperiment);
  });
}

}  // namespace drc::store
