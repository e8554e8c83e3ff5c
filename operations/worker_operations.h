#pragma once

// The one entry point of a solver worker process (drcd runs solves in a pool
// of forked, single-threaded workers): the
// daemon sends a job as a WorkerMessage (JSON with its long numeric arrays
// as binary, worker_message.h), the worker runs it with RunWorkerOperation
// and sends back the reply the same way. Transport-free; the framing
// between the processes is the daemon's.
//
// Below, NUMBERS means a reference {"offset", "count"} into the message's
// binary numbers (a JSON array of numbers in a job written by hand, as in
// tests, is not accepted there: only references).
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
//               "scenarios": {"rows": R, "cols": C, "values": NUMBERS (R*C)},
//               "state": STATE}
//   "controller.step"            request: StepRequest
//       fields: "controller_id" (string), "revision" (integer, the stored
//               state's), and either "state_digest" (the StateDigest of the
//               stored state, an unsigned 64-bit integer) or "state": STATE
//               (the stored state); optionally "spec_json" (string, the
//               stored create request text) and "scenarios"
//               {"rows","cols","values"} -- both or neither
//       reply: {"response": StepResponse, "state": STATE (to store as
//               revision + 1), "rebuilt": bool, "restored": bool}
//          or  {"cache_miss": true} when this worker does not hold that
//               state (ControllerCache::Holds) and the job left out the
//               state, or left out spec_json/scenarios for a controller
//               it has not built: send the job again with all three. The
//               usual step (the same worker as the last one, its answer
//               stored) sends only the digest and the measurement.
//   "controller.reset"           request: ResetRequest
//       fields: "controller_id", "revision", optional "spec_json" + "scenarios"
//       reply: {"controller": Controller (id = controller_id), "state": STATE}
//          or  {"cache_miss": true} as for a step.
//   "experiment.chunk"           request: ExperimentCreateRequest
//       fields: "first_run", "run_count" (integers), "include_trajectories"
//               (optional bool), "trajectory_values" (optional integer:
//               thin the trajectories to at most this many numbers a run)
//       reply: {"runs": [RUN, ...], "complete": bool}; RUN is
//               DecodeClosedLoopRun's JSON; complete is false when the
//               deadline cut the chunk short (the runs given are exact; run
//               the rest in another job).
// STATE is {"step": k, "nominal": NUMBERS (n), "has_plan": bool, "plan":
// NUMBERS, "adaptation": NUMBERS} with the plan and adaptation layouts of
// ControllerStateSnapshot (controller_operations.h), the store's
// ControllerStateRecord field for field.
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
#include "operations/worker_message.h"

namespace drc::operations {

/// What one worker process keeps between jobs.
struct WorkerState {
  DrcService service;          ///< the stateless operations (holds one NLP backend)
  ControllerCache controllers;  ///< built controllers, LRU
};

/// Runs one job (see the file comment for the shapes).
StatusOr<WorkerMessage> RunWorkerOperation(WorkerState& worker, const WorkerMessage& job);

/// {"result": reply} or {"error": {"code", "message", "field"}}.
nlohmann::json EncodeWorkerReply(const StatusOr<nlohmann::json>& outcome);

/// Inverse of EncodeWorkerReply; a reply of neither shape is kInternal.
StatusOr<nlohmann::json> DecodeWorkerReply(const nlohmann::json& reply);

/// The "scenarios" JSON of a job or reply, its values appended to `numbers`.
nlohmann::json EncodeScenarioMatrix(const ScenarioMatrix& matrix, std::vector<double>* numbers);
/// Reads "scenarios" with its values from `numbers`, bit-exact; a malformed
/// one is kInternal.
StatusOr<ScenarioMatrix> DecodeScenarioMatrix(const nlohmann::json& value, const std::vector<double>& numbers);

/// The STATE JSON of a snapshot, its arrays appended to `numbers`.
nlohmann::json EncodeState(const ControllerStateSnapshot& state, std::vector<double>* numbers);
/// Reads STATE with its arrays from `numbers`, bit-exact; a malformed one is
/// kInternal (a message is always drcd's or its worker's own).
StatusOr<ControllerStateSnapshot> DecodeState(const nlohmann::json& value, const std::vector<double>& numbers);

}  // namespace drc::operations
