#pragma once

// What the files of PostgresStore's methods share (postgres_store.cc: open,
// close, leases and run claims; postgres_store_controllers.cc: controllers
// and their stored answers; postgres_store_experiments.cc: experiments and
// their runs): the selected columns, row decoding and the exception guard.
// Not part of the store's contract: only server/store/postgres_*.cc
// include it.

#include <cstdint>
#include <exception>
#include <new>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "server/store/double_blob.h"
#include "server/store/postgres_connection.h"
#include "server/store/store.h"

namespace drc::store {

/// The columns ReadController decodes, with their FROM clause (aliases c
/// for controllers, s for controller_states).
inline constexpr const char* kPgControllerColumns =
    "c.id, c.owner, c.spec_json, c.scenario_rows, c.scenario_cols, c.scenarios, c.created_unix_ms, "
    "s.step, s.nominal, s.plan, s.adaptation, s.revision "
    "FROM controllers AS c JOIN controller_states AS s ON s.controller_id = c.id ";

/// The columns ReadExperiment decodes, unqualified (alias-free FROM
/// experiments), and qualified with alias e for joins.
inline constexpr const char* kPgExperimentColumns =
    "id, owner, spec_json, status, runs_total, runs_done, result_json, error, created_unix_ms, updated_unix_ms ";
inline constexpr const char* kPgQualifiedExperimentColumns =
    "e.id, e.owner, e.spec_json, e.status, e.runs_total, e.runs_done, e.result_json, e.error, e.created_unix_ms, "
    "e.updated_unix_ms ";

/// Reads one row's columns, keeping the first failure, so that a record is
/// decoded in straight-line code and checked once at the end.
class PgRowReader {
 public:
  PgRowReader(const PgResult& result, int row) : result_(result), row_(row) {}

  bool IsNull(int column) const { return result_.IsNull(row_, column); }
  std::string Text(int column) const { return result_.Text(row_, column); }

  std::int64_t Int(int column) {
    if (!status_.ok()) return 0;
    StatusOr<std::int64_t> value = result_.Int64(row_, column);
    if (!value.ok()) {
      status_ = value.status();
      return 0;
    }
    return *value;
  }

  std::vector<double> Doubles(int column, const std::string& what, std::optional<std::size_t> expected = {}) {
    if (!status_.ok()) return {};
    StatusOr<std::vector<double>> values = DecodeDoubles(result_.Bytes(row_, column), what, expected);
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
  const PgResult& result_;
  const int row_;
  Status status_;
};

/// Decodes row `row` of a statement selecting kPgControllerColumns;
/// kInternal for a corrupt row.
StatusOr<ControllerRecord> ReadPgController(const PgResult& result, int row);


/// Decodes row `row` of a statement selecting kPgExperimentColumns from
/// column `first` on; kInternal for a corrupt row (an unknown status).
StatusOr<ExperimentRecord> ReadPgExperiment(const PgResult& result, int row, int first = 0);

/// Every row of `result` decoded with `read(result, row)`.
template <typename Record, typename Reader>
StatusOr<std::vector<Record>> ReadPgRows(const PgResult& result, Reader read) {
  std::vector<Record> records;
  records.reserve(static_cast<std::size_t>(result.rows()));
  for (int row = 0; row < result.rows(); ++row) {
    StatusOr<Record> record = read(result, row);
    if (!record.ok()) return record.status();
    records.push_back(std::move(*record));
  }
  return records;
}

/// The single bigint of a one-row aggregate (a count or sum).
StatusOr<std::int64_t> SingleInt64(const StatusOr<PgResult>& result);

/// Runs `body`, turning an escaping exception into a Status, so that no
/// public method throws.
template <typename Body>
auto Guarded(Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::kInternal, std::string("store: ") + e.what());
  }
}

}  // namespace drc::store
