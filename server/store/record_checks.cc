#include "server/store/record_checks.h"

#include <chrono>

#include "server/store/double_blob.h"

namespace drc::store {
namespace {

bool ShapeMatches(std::int64_t rows, std::int64_t cols, std::size_t size) {
  if (rows < 0 || cols < 0) return false;
  if (rows == 0 || cols == 0) return size == 0;
  const auto columns = static_cast<std::uint64_t>(cols);
  return size % columns == 0 && size / columns == static_cast<std::uint64_t>(rows);
}

}  // namespace

Status ValidateState(const ControllerStateRecord& state, const std::string& prefix) {
  if (state.step < 0) return Status::Invalid(prefix + "/step", "must be >= 0");
  DRC_RETURN_IF_ERROR(CheckFinite(state.nominal, prefix + "/nominal"));
  if (!state.has_plan && !state.plan.empty()) {
    return Status::Invalid(prefix + "/plan", "must be empty when has_plan is false");
  }
  DRC_RETURN_IF_ERROR(CheckFinite(state.plan, prefix + "/plan"));
  return CheckFinite(state.adaptation, prefix + "/adaptation");
}

Status ValidateControllerDraft(const ControllerRecord& draft) {
  if (!ShapeMatches(draft.scenario_rows, draft.scenario_cols, draft.scenarios.size())) {
    return Status::Invalid("/scenarios", "has " + std::to_string(draft.scenarios.size()) + " values, not " +
                                             std::to_string(draft.scenario_rows) + " rows x " +
                                             std::to_string(draft.scenario_cols) + " columns");
  }
  DRC_RETURN_IF_ERROR(CheckFinite(draft.scenarios, "/scenarios"));
  return ValidateState(draft.state, "/state");
}

Status ControllerQuotaStatus(std::int64_t owned, std::int64_t limit) {
  if (limit <= 0 || owned < limit) return Status();
  return Status(StatusCode::kQuotaExceeded,
                "the quota of " + std::to_string(limit) + " controllers per token is used up; delete one first");
}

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

Status RunIndexOutOfRange(std::int64_t run_index, std::int64_t runs_total) {
  return Status::Invalid("/run_index", "run " + std::to_string(run_index) + " is not in [0, " +
                                           std::to_string(runs_total) + ")");
}

Status RunAlreadyRecorded(std::int64_t run_index) {
  return Status::Invalid("/run_index", "run " + std::to_string(run_index) + " is already recorded");
}

Status RevisionConflict(const std::string& id, std::int64_t expected, std::int64_t stored) {
  return Status(StatusCode::kAborted, "revision conflict on controller " + id + ": expected revision " +
                                          std::to_string(expected) + ", stored " + std::to_string(stored) +
                                          " (two steps of one controller interleaved)");
}

Status ControllerNotFound(const std::string& id) {
  return Status(StatusCode::kNotFound, "controller " + id + " not found");
}

Status ExperimentNotFound(const std::string& id) {
  return Status(StatusCode::kNotFound, "experiment " + id + " not found");
}

bool ParseExperimentStatus(const std::string& name, ExperimentStatus* status) {
  for (ExperimentStatus candidate : {ExperimentStatus::kQueued, ExperimentStatus::kRunning, ExperimentStatus::kDone,
                                     ExperimentStatus::kFailed, ExperimentStatus::kCancelled}) {
    if (name == ExperimentStatusName(candidate)) {
      *status = candidate;
      return true;
    }
  }
  return false;
}

std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace drc::store
