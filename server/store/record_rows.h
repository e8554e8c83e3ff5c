#pragma once

// The decoding of a stored row into a record, written once for both
// backends: SqliteStore's RowReader and PostgresStore's PgRowReader read
// the same columns in the same order (each backend's SELECT lists them so),
// and both offer Text(column), Int(column), IsNull(column),
// Doubles(column, what, expected count), Fail(status) and status(), keeping
// the first failure. A failure is kInternal naming the record: the row was
// damaged or written by something else.

#include <cstddef>
#include <string>

#include "common/status.h"
#include "server/store/record_checks.h"
#include "server/store/store.h"

namespace drc::store {

/// The state columns step, nominal, plan (NULL: no plan), adaptation
/// (NULL: none, as written for an empty one and as a row from before the
/// column has it), revision from column `first` on, into `state` (failures
/// kept in `reader`).
template <typename Reader>
void ReadStateColumns(Reader& reader, int first, const std::string& id, ControllerStateRecord* state) {
  state->step = reader.Int(first);
  state->nominal = reader.Doubles(first + 1, "nominal state of controller " + id);
  state->has_plan = !reader.IsNull(first + 2);
  if (state->has_plan) state->plan = reader.Doubles(first + 2, "plan of controller " + id);
  if (!reader.IsNull(first + 3)) state->adaptation = reader.Doubles(first + 3, "adaptation of controller " + id);
  state->revision = reader.Int(first + 4);
}

/// A controller with its state: id, owner, spec_json, scenario_rows,
/// scenario_cols, scenarios, created_unix_ms, then the state columns.
template <typename Reader>
StatusOr<ControllerRecord> ReadControllerColumns(Reader& reader) {
  ControllerRecord record;
  record.id = reader.Text(0);
  record.owner = reader.Text(1);
  record.spec_json = reader.Text(2);
  record.scenario_rows = reader.Int(3);
  record.scenario_cols = reader.Int(4);
  if (record.scenario_rows < 0 || record.scenario_cols < 0) {
    reader.Fail(Status(StatusCode::kInternal, "corrupt store: negative scenario shape of controller " + record.id));
  } else {
    // The schemas' CHECKs already tie the length to the shape; checked
    // again because a damaged page, a restored dump or a hand edit can
    // slip past them.
    record.scenarios = reader.Doubles(5, "scenarios of controller " + record.id,
                                      static_cast<std::size_t>(record.scenario_rows * record.scenario_cols));
  }
  record.created_unix_ms = reader.Int(6);
  ReadStateColumns(reader, 7, record.id, &record.state);
  if (!reader.status().ok()) return reader.status();
  return record;
}

/// A listing's row: id, spec_json, scenario_rows, scenario_cols, step,
/// revision, created_unix_ms.
template <typename Reader>
StatusOr<ControllerSummary> ReadSummaryColumns(Reader& reader) {
  ControllerSummary summary;
  summary.id = reader.Text(0);
  summary.spec_json = reader.Text(1);
  summary.scenario_rows = reader.Int(2);
  summary.scenario_cols = reader.Int(3);
  summary.step = reader.Int(4);
  summary.revision = reader.Int(5);
  summary.created_unix_ms = reader.Int(6);
  if (!reader.status().ok()) return reader.status();
  return summary;
}

/// An experiment from column `first` on: id, owner, spec_json, status,
/// runs_total, runs_done, result_json, error, created_unix_ms,
/// updated_unix_ms; an unknown status is a corruption.
template <typename Reader>
StatusOr<ExperimentRecord> ReadExperimentColumns(Reader& reader, int first = 0) {
  ExperimentRecord record;
  record.id = reader.Text(first);
  record.owner = reader.Text(first + 1);
  record.spec_json = reader.Text(first + 2);
  const std::string status_name = reader.Text(first + 3);
  record.runs_total = reader.Int(first + 4);
  record.runs_done = reader.Int(first + 5);
  record.result_json = reader.Text(first + 6);
  record.error = reader.Text(first + 7);
  record.created_unix_ms = reader.Int(first + 8);
  record.updated_unix_ms = reader.Int(first + 9);
  if (!reader.status().ok()) return reader.status();
  if (!ParseExperimentStatus(status_name, &record.status)) {
    return Status(StatusCode::kInternal,
                  "corrupt store: experiment " + record.id + " has status '" + status_name + "'");
  }
  return record;
}

/// A new controller as CreateController stores it: `draft` (validated
/// already) with a fresh id, created now, at revision 1, and no plan
/// values without has_plan; kUnavailable when no random id can be drawn.
StatusOr<ControllerRecord> NewControllerRecord(const ControllerRecord& draft);

/// A new experiment as CreateExperiment stores it: a fresh id, queued, no
/// runs, created and updated now; kUnavailable when no random id can be
/// drawn (RandomHexId).
StatusOr<ExperimentRecord> NewExperimentRecord(const std::string& owner, const std::string& spec_json,
                                               std::int64_t runs_total);

}  // namespace drc::store
