#pragma once

// The one entry point of a solver worker process (drcd runs solves in a pool
// of forked, single-threaded workers): the
// daemon sends a job as JSON, the worker runs it with RunWorkerOperation
// and sends back the reply. Transport-free; the framing between the
// processes is the daemon's.
//
// ---- job ---------------------------------------------------------------------
//   {"op": OP, "request": {...}, "deadline_ms": D, ...op-specific fields}
// "request" is the HTTP body of the operation (its errors are reported with
// JSON pointers relative to it, exactly as the HTTP contract wants).
// "deadline_ms" (optional, number >= 0) is the time the job has left when
// the worker receives it; every solve of the job gets at most that as its
// time limit (SolverOptions::time_limit_s), so a step or solve ends
// itself with status time_limit before the daemon has to kill the worker.
// A job that arrives with no time left fails with kDeadlineExceeded.
//
// OP and its reply (the value of a successful StatusOr):
//   "tighten", "solve", "scenario-count", "mmd", "radius"
//       reply: the operation's HTTP response JSON (RunJsonOperation). The
//       deadline caps "solve"'s options.time_limit_s; the others have no
//       time limit to set and are only refused when already late.
//   "controller.create"          fields: "controller_id" (optional string)
//       reply: {"controller": Controller (id = controller_id, or "" for the
//                daemon to fill in once the store has assigned one),
//               "scenarios": {"rows": R, "cols": C, "values": [R*C numbers]},
//               "state": STATE}
//   "controller.step"            request: StepRequest
//       fields: "controller_id" (string), "revision" (integer, the stored
//               state's), "state": STATE (the stored state),
//               "spec_json" (string, the stored create request text) and
//               "scenarios" {"rows","cols","values"} -- both or neither
//       reply: {"response": StepResponse, "state": STATE (to store as
//               revision + 1), "rebuilt": bool}
//          or  {"cache_miss": true} when spec_json/scenarios were left out
//               and this worker does not hold the controller at that
//               revision and state: send the job again with them.
//   "controller.reset"           request: ResetRequest
//       fields: "controller_id", "revision", optional "spec_json" + "scenarios"
//       reply: {"controller": Controller (id = controller_id), "state": STATE}
//          or  {"cache_miss": true} as for a step.
//   "experiment.chunk"           request: ExperimentCreateRequest
//       fields: "first_run", "run_count" (integers), "include_trajectories"
//               (optional bool)
//       reply: {"runs": [RUN, ...], "complete": bool}; RUN is
//               DecodeClosedLoopRun's JSON; complete is false when the
//               deadline cut the chunk short (the runs given are exact; run
//               the rest in another job).
// STATE is {"step": k, "nominal": [n], "has_plan": bool, "plan": [..]} with
// the plan layout of ControllerStateSnapshot (controller_operations.h), the
// store's ControllerStateRecord field for field.
//
// ---- errors ------------------------------------------------------------------
// A failed job is a Status: the request's own errors (kInvalidArgument with
// a pointer into "request", kResourceExhausted), kDeadlineExceeded, and
// kInternal for a malformed job (a daemon bug; the message names the job
// field) or stored parts that no longer rebuild. EncodeWorkerReply /
// DecodeWorkerReply carry either outcome across the process boundary:
//   {"result": REPLY}  or  {"error": {"code": "invalid_argument",
//                                      "message": "...", "field": "/x"}}

#include <nlohmann/json.hpp>

#include "operations/controller_operations.h"
#include "operations/drc_service.h"

namespace drc::operations {

/// What one worker process keeps between jobs.
struct WorkerState {
  DrcService service;          ///< the stateless operations (holds one NLP backend)
  ControllerCache controllers;  ///< built controllers, LRU
};

/// Runs one job (see the file comment for the shapes).
StatusOr<nlohmann::json> RunWorkerOperation(WorkerState& worker, const nlohmann::json& job);

/// {"result": reply} or {"error": {"code", "message", "field"}}.
nlohmann::json EncodeWorkerReply(const StatusOr<nlohmann::json>& outcome);

/// Inverse of EncodeWorkerReply; a reply of neither shape is kInternal.
StatusOr<nlohmann::json> DecodeWorkerReply(const nlohmann::json& reply);

/// The STATE JSON of a snapshot.
nlohmann::json EncodeState(const ControllerStateSnapshot& state);
/// Reads STATE; errors are kInvalidArgument at pointers under "/state".
StatusOr<ControllerStateSnapshot> DecodeState(const nlohmann::json& value);

}  // namespace drc::operations
