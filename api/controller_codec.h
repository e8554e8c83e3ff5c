#pragma once

// JSON <-> the controller and experiment model (api/controller_model.h), as
// api/openapi.yaml spells it. Same rules as api/json_codec.h: strict objects
// (unknown fields are errors), types, required fields, enum strings, finite
// numbers (NaN, Inf and, through ParseJson, duplicate keys rejected),
// integer-valued integers, non-ragged matrices, the contract's sizes
// (matrices of the system, cost and noise at most 64 x 64, state vectors of
// 1 to 64 entries, at most 100000 samples) and checks local to one object
// (A square, B with A's rows, input bounds of equal length and lower <=
// upper, exactly one form of noise and of scenarios). The request decoders
// then check agreement across objects (api/controller_checks.h: Q, R,
// initial_state, bounds, noise, error_samples, constraints, methods and an
// experiment's plant against n and m), so a decoded request has no field a
// solver would refuse later.
// Errors are Status::Invalid with a JSON pointer into the request
// ("/system/A/1/0", "/scenarios/error_samples", "/constraints/0/method/epsilon").
//
// Response decoders accept null (read as NaN) for every number, like the
// response decoders of json_codec.h. Encode(x) produces exactly what the
// decoders accept, so Decode(Encode(x)) == x for valid x.

#include <nlohmann/json.hpp>

#include "api/controller_model.h"
#include "common/status.h"

namespace drc::api {

/// POST /v1/controllers body.
StatusOr<ControllerCreateRequest> DecodeControllerCreateRequest(const nlohmann::json& value);
/// POST /v1/controllers/{id}/step body.
StatusOr<StepRequest> DecodeStepRequest(const nlohmann::json& value);
/// POST /v1/controllers/{id}/reset body.
StatusOr<ResetRequest> DecodeResetRequest(const nlohmann::json& value);
/// POST /v1/experiments body; "scenarios" may not be error_samples.
StatusOr<ExperimentCreateRequest> DecodeExperimentCreateRequest(const nlohmann::json& value);

/// The Controller schema (create, get and reset answers).
StatusOr<ControllerView> DecodeControllerView(const nlohmann::json& value);
/// The ControllerList schema.
StatusOr<ControllerList> DecodeControllerList(const nlohmann::json& value);
/// The StepResponse schema.
StatusOr<StepResponse> DecodeStepResponse(const nlohmann::json& value);
/// The ClosedLoopResult schema.
StatusOr<ClosedLoopResultModel> DecodeClosedLoopResult(const nlohmann::json& value);
/// The Experiment schema.
StatusOr<ExperimentView> DecodeExperimentView(const nlohmann::json& value);
/// The ExperimentList schema.
StatusOr<ExperimentList> DecodeExperimentList(const nlohmann::json& value);
/// One run as a worker reports it: {"run", "satisfied": [[bool..]..],
/// "cost", "failed_steps", "solve_time_ms": [..], and optionally "states",
/// "nominal", "inputs" (matrices)}. Rows of "satisfied" may be empty (no
/// constraints) but all have the same length.
StatusOr<ClosedLoopRunModel> DecodeClosedLoopRun(const nlohmann::json& value);

/// Encoders; optional parts are omitted when absent/empty, defaults are
/// written out (seed, stationary, options, a level's bound and dimension).
nlohmann::json Encode(const ControllerCreateRequest& request);
/// See Encode(const ControllerCreateRequest&).
nlohmann::json Encode(const StepRequest& request);
/// See Encode(const ControllerCreateRequest&).
nlohmann::json Encode(const ResetRequest& request);
/// See Encode(const ControllerCreateRequest&).
nlohmann::json Encode(const ExperimentCreateRequest& request);
/// Response encoders; the contract's nullable numbers (objective, mean_cost,
/// cost_standard_error, a run's cost) are explicit nulls when non-finite
/// (api::NullableNumber), any other non-finite number is left for
/// api::RequireFiniteNumbers to refuse.
nlohmann::json Encode(const ControllerView& view);
/// See Encode(const ControllerView&).
nlohmann::json Encode(const ControllerList& list);
/// See Encode(const ControllerView&).
nlohmann::json Encode(const StepResponse& response);
/// See Encode(const ControllerView&).
nlohmann::json Encode(const ClosedLoopResultModel& result);
/// See Encode(const ControllerView&).
nlohmann::json Encode(const ExperimentView& view);
/// See Encode(const ControllerView&).
nlohmann::json Encode(const ExperimentList& list);
/// See Encode(const ControllerView&); the trajectories only when non-empty.
nlohmann::json Encode(const ClosedLoopRunModel& run);

}  // namespace drc::api
