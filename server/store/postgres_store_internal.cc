#include "server/store/postgres_store_internal.h"

#include "server/store/record_checks.h"
#include "server/store/record_rows.h"

namespace drc::store {

StatusOr<ControllerRecord> ReadPgController(const PgResult& result, int row) {
  PgRowReader reader(result, row);
  return ReadControllerColumns(reader);
}

StatusOr<ExperimentRecord> ReadPgExperiment(const PgResult& result, int row, int first) {
  PgRowReader reader(result, row);
  return ReadExperimentColumns(reader, first);
}

StatusOr<std::int64_t> SingleInt64(const StatusOr<PgResult>& result) {
  if (!result.ok()) return result.status();
  if (result->rows() != 1) return Status(StatusCode::kInternal, "an aggregate query returned no row");
  return result->Int64(0, 0);
}

}  // namespace drc::store
