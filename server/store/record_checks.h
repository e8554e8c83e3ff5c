#pragma once

// The checks every store backend makes of what it is given, and the quota
// refusals it answers, in one place so that both backends refuse the same
// values with the same field and message (store.h states them).

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/status.h"
#include "server/store/store.h"

namespace drc::store {

/// kInvalidArgument at prefix + "/step" (negative), "/nominal/i",
/// "/plan/i" and "/adaptation/i" (not finite) or "/plan" (a plan without
/// has_plan).
Status ValidateState(const ControllerStateRecord& state, const std::string& prefix);

/// The checks of CreateController's draft: the scenario shape and values,
/// then the state (fields under "/state").
Status ValidateControllerDraft(const ControllerRecord& draft);

/// kQuotaExceeded when `owned` controllers reach `limit` (0: no limit).
Status ControllerQuotaStatus(std::int64_t owned, std::int64_t limit);

/// kInvalidArgument at "/runs" when `runs` alone exceed `limit`,
/// kQuotaExceeded at "/runs" when `queued` plus `runs` do (0: no limit).
Status RunQuotaStatus(std::int64_t queued, std::int64_t runs, std::int64_t limit);

/// The refusal of a run index out of [0, runs_total) (at "/run_index").
Status RunIndexOutOfRange(std::int64_t run_index, std::int64_t runs_total);

/// The refusal of a run recorded twice (at "/run_index").
Status RunAlreadyRecorded(std::int64_t run_index);

/// kAborted "revision conflict ..." for a state write whose expected
/// revision is not the stored one.
Status RevisionConflict(const std::string& id, std::int64_t expected, std::int64_t stored);

/// kNotFound "controller <id> not found" (also for another owner's).
Status ControllerNotFound(const std::string& id);

/// kNotFound "experiment <id> not found" (also for another owner's).
Status ExperimentNotFound(const std::string& id);

/// The experiment status named `name` (ExperimentStatusName's words);
/// false for an unknown name.
bool ParseExperimentStatus(const std::string& name, ExperimentStatus* status);

/// Wall-clock milliseconds since the Unix epoch (the records' timestamps).
std::int64_t NowUnixMs();

}  // namespace drc::store
