#include "server/store/record_rows.h"

#include <utility>

#include "server/store/random_id.h"

namespace drc::store {

StatusOr<ControllerRecord> NewControllerRecord(const ControllerRecord& draft) {
  StatusOr<std::string> id = RandomHexId();
  if (!id.ok()) return id.status();
  ControllerRecord record = draft;
  record.id = std::move(*id);
  record.created_unix_ms = NowUnixMs();
  record.state.revision = 1;
  if (!record.state.has_plan) record.state.plan.clear();
  return record;
}

StatusOr<ExperimentRecord> NewExperimentRecord(const std::string& owner, const std::string& spec_json,
                                               std::int64_t runs_total) {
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
  return record;
}

}  // namespace drc::store
