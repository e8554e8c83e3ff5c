#pragma once

// What the files of SqliteStore's methods share (sqlite_store.cc: open and close;
// sqlite_store_controllers.cc: controllers and their stored answers;
// sqlite_store_experiments.cc: experiments and their runs): the prepared
// statements, the write transaction, row decoding and small checks. Not
// part of the store's contract: only server/store/sqlite_store*.cc include it.

#include <cstdint>
#include <exception>
#include <mutex>
#include <new>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "server/store/double_blob.h"
#include "server/store/record_checks.h"
#include "server/store/record_rows.h"
#include "server/store/sqlite_handle.h"
#include "server/store/sqlite_store.h"

namespace drc::store {

/// Every statement the store runs, compiled once at Open (SQLite reprepares
/// them by itself if the schema ever changes under them).
struct PreparedStatements {
  SqliteStatement begin;
  SqliteStatement commit;
  SqliteStatement rollback;
  // One state write inside a commit group, undone alone when it fails.
  SqliteStatement savepoint;
  SqliteStatement release_savepoint;
  SqliteStatement rollback_to_savepoint;

  SqliteStatement insert_controller;
  SqliteStatement insert_state;
  SqliteStatement select_controller;
  SqliteStatement select_state;
  SqliteStatement select_controller_owner;
  SqliteStatement count_all_controllers;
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
  SqliteStatement select_run_recorded;
  SqliteStatement finish_experiment;
  SqliteStatement count_queued_runs;
};

/// Compiles every statement of PreparedStatements on `db` (schema migrated).
Status PrepareAll(SqliteDatabase& db, PreparedStatements& statements);

/// Reads one row's columns, keeping the first failure, so that a record is
/// decoded in straight-line code and checked once at the end.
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

/// Decodes a row of the statements that select a controller with its state;
/// kInternal for a corrupt row.
StatusOr<ControllerRecord> ReadController(const SqliteStatement& statement);

/// Decodes a row of the statements that select an experiment; kInternal for
/// a corrupt row (an unknown status among them).
StatusOr<ExperimentRecord> ReadExperiment(const SqliteStatement& statement);

/// Runs a statement of one integer column bound to `owner` (a count or sum).
StatusOr<std::int64_t> CountOf(SqliteStatement& statement, const std::string& owner);

/// Collects every row of a statement whose parameters are already bound.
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

/// Steps a statement expected to return at most one row and decodes it;
/// std::nullopt when there is none.
template <typename Record, typename Reader>
StatusOr<std::optional<Record>> ReadOne(SqliteStatement& statement, Reader read) {
  StatusOr<bool> row = statement.Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::optional<Record>();
  StatusOr<Record> record = read(statement);
  if (!record.ok()) return record.status();
  return std::optional<Record>(std::move(*record));
}

/// A write transaction: BEGIN IMMEDIATE takes the write lock up front, so a
/// transaction never fails half-way for want of it, and a read inside it
/// (the revision check) sees what the write will replace. Rolls back unless
/// committed, also during stack unwinding.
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

/// Runs `body` under the store's mutex, turning an exception into a Status so
/// that no public method throws.
template <typename Body>
auto SqliteStore::Locked(Body&& body) -> decltype(body()) {
  try {
    std::lock_guard<std::mutex> guard(mutex_);
    if (group_ != nullptr) EndGroupLocked();
    return body();
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::kInternal, std::string("store: ") + e.what());
  }
}

}  // namespace drc::store
