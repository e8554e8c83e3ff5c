#include "operations/worker_operations.h"

#include <algorithm>
#include <chrono>
#include <string>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "api/json_reader.h"
#include "operations/json_operations.h"
#include "operations/request_builder.h"

namespace drc::operations {
namespace {

using nlohmann::json;
using api::json_reader::Reader;
using Clock = std::chrono::steady_clock;

// A malformed job is the daemon's bug, never the user's 4xx.
Status BadJob(const Status& status) {
  return Status(StatusCode::kInternal, "bad worker job: " + status.ToString());
}

// The job's envelope, read once for every operation.
struct Job {
  std::string op;
  const json* request = nullptr;
  Deadline deadline;
  double seconds_left = 0;  // meaningful with a deadline
};

StatusOr<Job> ReadJob(const json& value) {
  Job job;
  api::json_reader::DecodeContext context(api::json_reader::NumberPolicy::kFinite);
  Reader reader(&value, "", &context);
  if (reader.IsObject()) {
    reader.Required("op").ReadString(&job.op);
    reader.Required("request").IsObject();
    std::optional<double> deadline_ms;
    reader.Field("deadline_ms").ReadNumber(&deadline_ms, api::json_reader::kNonNegative);
    if (deadline_ms) {
      job.seconds_left = *deadline_ms / 1000;
      job.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double, std::milli>(*deadline_ms));
    }
  }
  if (context.failed()) return BadJob(context.status());
  job.request = &value.at("request");
  return job;
}

ScenarioMatrix ReadScenarioMatrix(const Reader& reader) {
  ScenarioMatrix matrix;
  if (!reader.StrictObject({"rows", "cols", "values"})) return matrix;
  reader.Required("rows").ReadInteger(&matrix.rows, api::json_reader::kPositiveInteger);
  reader.Required("cols").ReadInteger(&matrix.cols, api::json_reader::kPositiveInteger);
  reader.Required("values").ReadNumbers(&matrix.values, api::json_reader::kNonEmpty);
  return matrix;
}

json EncodeScenarioMatrix(const ScenarioMatrix& matrix) {
  return json::object({{"rows", matrix.rows}, {"cols", matrix.cols}, {"values", matrix.values}});
}

void ReadStateFields(const Reader& reader, ControllerStateSnapshot* state) {
  if (!reader.StrictObject({"step", "nominal", "has_plan", "plan"})) return;
  reader.Required("step").ReadInteger(&state->step, api::json_reader::IntegerRange{0, INT32_MAX});
  reader.Required("nominal").ReadNumbers(&state->nominal, api::json_reader::kNonEmpty);
  reader.Required("has_plan").ReadBoolean(&state->has_plan);
  reader.Required("plan").ReadNumbers(&state->plan, api::json_reader::kAnySize);
}

// The controller fields of a step or reset job.
struct ControllerJob {
  std::string id;
  std::int64_t revision = 0;
  std::optional<StoredController> stored;
  std::optional<ControllerStateSnapshot> state;
};

StatusOr<ControllerJob> ReadControllerJob(const json& value, bool state_required) {
  ControllerJob job;
  api::json_reader::DecodeContext context(api::json_reader::NumberPolicy::kFinite);
  Reader reader(&value, "", &context);
  reader.Required("controller_id").ReadString(&job.id);
  reader.Required("revision").ReadInteger(&job.revision, api::json_reader::IntegerRange{0, INT64_MAX});
  Reader state = state_required ? reader.Required("state") : reader.Field("state");
  state.Decode(&job.state, ReadStateFields);
  if (reader.Has("spec_json") != reader.Has("scenarios")) {
    reader.Field(reader.Has("spec_json") ? "scenarios" : "spec_json").Fail("is required with the other stored part");
  }
  if (reader.Has("spec_json")) {
    StoredController stored;
    reader.Field("spec_json").ReadString(&stored.spec_json);
    stored.scenarios = ReadScenarioMatrix(reader.Field("scenarios"));
    job.stored = std::move(stored);
  }
  if (context.failed()) return BadJob(context.status());
  return job;
}

// Caps "solve"'s own time limit at the time left; leaves a malformed
// options object alone for the decoder to report.
json WithTimeLimit(const json& request, double seconds_left) {
  json capped = request;
  auto options = capped.find("options");
  if (options == capped.end()) {
    capped["options"] = json::object({{"time_limit_s", seconds_left}});
    return capped;
  }
  if (!options->is_object()) return capped;
  auto limit = options->find("time_limit_s");
  if (limit == options->end()) {
    (*options)["time_limit_s"] = seconds_left;
  } else if (limit->is_number() && limit->get<double>() > seconds_left) {
    *limit = seconds_left;
  }
  return capped;
}

StatusOr<json> RunCreate(const json& job, const Job& envelope) {
  StatusOr<api::ControllerCreateRequest> request = api::DecodeControllerCreateRequest(*envelope.request);
  if (!request.ok()) return request.status();
  std::string id;
  if (auto found = job.find("controller_id"); found != job.end()) {
    if (!found->is_string()) return BadJob(Status::Invalid("/controller_id", "must be a string"));
    id = found->get<std::string>();
  }
  StatusOr<BuiltController> built = BuildController(*request);
  if (!built.ok()) return built.status();
  built->view.id = id;
  return json::object({{"controller", api::Encode(built->view)},
                       {"scenarios", EncodeScenarioMatrix(built->scenarios)},
                       {"state", EncodeState(built->state)}});
}

const json kCacheMiss = json::object({{"cache_miss", true}});

StatusOr<json> RunStep(WorkerState& worker, const json& job, const Job& envelope) {
  StatusOr<api::StepRequest> request = api::DecodeStepRequest(*envelope.request);
  if (!request.ok()) return request.status();
  StatusOr<ControllerJob> controller = ReadControllerJob(job, /*state_required=*/true);
  if (!controller.ok()) return controller.status();
  if (!controller->stored && !worker.controllers.Contains(controller->id)) {
    return kCacheMiss;
  }
  StatusOr<StepOutcome> outcome =
      worker.controllers.Step(controller->id, controller->revision, controller->stored ? &*controller->stored : nullptr,
                              *controller->state, ToEigen(request->x), envelope.deadline);
  if (!outcome.ok()) return outcome.status();
  return json::object({{"response", api::Encode(outcome->response)},
                       {"state", EncodeState(outcome->state)},
                       {"rebuilt", outcome->rebuilt},
                       {"restored", outcome->restored}});
}

StatusOr<json> RunReset(WorkerState& worker, const json& job, const Job& envelope) {
  StatusOr<api::ResetRequest> request = api::DecodeResetRequest(*envelope.request);
  if (!request.ok()) return request.status();
  StatusOr<ControllerJob> controller = ReadControllerJob(job, /*state_required=*/false);
  if (!controller.ok()) return controller.status();
  if (!controller->stored && !worker.controllers.Contains(controller->id)) return kCacheMiss;
  StatusOr<ResetOutcome> outcome =
      worker.controllers.Reset(controller->id, controller->revision,
                               controller->stored ? &*controller->stored : nullptr, ToEigen(request->initial_state));
  if (!outcome.ok()) return outcome.status();
  return json::object({{"controller", api::Encode(outcome->controller)}, {"state", EncodeState(outcome->state)}});
}

StatusOr<json> RunChunk(const json& job, const Job& envelope) {
  StatusOr<api::ExperimentCreateRequest> request = api::DecodeExperimentCreateRequest(*envelope.request);
  if (!request.ok()) return request.status();
  api::json_reader::DecodeContext context(api::json_reader::NumberPolicy::kFinite);
  Reader reader(&job, "", &context);
  int first_run = 0, run_count = 0;
  ExperimentChunkOptions options;
  reader.Required("first_run").ReadInteger(&first_run);
  reader.Required("run_count").ReadInteger(&run_count);
  reader.Field("include_trajectories").ReadBoolean(&options.include_trajectories);
  if (context.failed()) return BadJob(context.status());
  options.deadline = envelope.deadline;
  StatusOr<ExperimentChunk> chunk = RunExperimentChunk(*request, first_run, run_count, options);
  if (!chunk.ok()) {
    // The range is the daemon's, not the user's.
    const std::string& field = chunk.status().field();
    if (field == "/first_run" || field == "/run_count") return BadJob(chunk.status());
    return chunk.status();
  }
  json runs = json::array();
  for (const api::ClosedLoopRunModel& run : chunk->runs) runs.push_back(api::Encode(run));
  return json::object({{"runs", std::move(runs)}, {"complete", chunk->complete}});
}

}  // namespace

StatusOr<json> RunWorkerOperation(WorkerState& worker, const json& job) {
  StatusOr<Job> envelope = ReadJob(job);
  if (!envelope.ok()) return envelope.status();
  if (envelope->deadline && envelope->seconds_left <= 0) {
    return Status(StatusCode::kDeadlineExceeded, "the job's deadline passed before it started");
  }
  const std::string& op = envelope->op;
  if (IsJsonOperation(op)) {
    if (op == "solve" && envelope->deadline) {
      return RunJsonOperation(worker.service, op, WithTimeLimit(*envelope->request, envelope->seconds_left));
    }
    return RunJsonOperation(worker.service, op, *envelope->request);
  }
  StatusOr<json> answer = BadJob(Status::Invalid("/op", "unknown operation '" + op + "'"));
  if (op == "controller.create") answer = RunCreate(job, *envelope);
  if (op == "controller.step") answer = RunStep(worker, job, *envelope);
  if (op == "controller.reset") answer = RunReset(worker, job, *envelope);
  if (op == "experiment.chunk") answer = RunChunk(job, *envelope);
  // JSON operations pass the same guard inside RunJsonOperation.
  if (answer.ok()) DRC_RETURN_IF_ERROR(api::RequireFiniteNumbers(*answer));
  return answer;
}

json EncodeState(const ControllerStateSnapshot& state) {
  return json::object(
      {{"step", state.step}, {"nominal", state.nominal}, {"has_plan", state.has_plan}, {"plan", state.plan}});
}

StatusOr<ControllerStateSnapshot> DecodeState(const json& value) {
  return api::json_reader::DecodeDocument<ControllerStateSnapshot>(value, "/state",
                                                                   api::json_reader::NumberPolicy::kFinite,
                                                                   ReadStateFields);
}

json EncodeWorkerReply(const StatusOr<json>& outcome) {
  if (outcome.ok()) return json::object({{"result", *outcome}});
  const Status& status = outcome.status();
  return json::object({{"error", json::object({{"code", StatusCodeName(status.code())},
                                               {"message", status.message()},
                                               {"field", status.field()}})}});
}

StatusOr<json> DecodeWorkerReply(const json& reply) {
  if (reply.is_object() && reply.size() == 1 && reply.contains("result")) return reply.at("result");
  if (reply.is_object() && reply.size() == 1 && reply.contains("error") && reply.at("error").is_object()) {
    const json& error = reply.at("error");
    auto text = [&error](const char* name) {
      auto found = error.find(name);
      return found != error.end() && found->is_string() ? found->get<std::string>() : std::string();
    };
    const std::string code = text("code");
    for (StatusCode candidate :
         {StatusCode::kInvalidArgument, StatusCode::kResourceExhausted, StatusCode::kDeadlineExceeded,
          StatusCode::kNotFound, StatusCode::kInternal, StatusCode::kUnavailable, StatusCode::kCancelled,
          StatusCode::kAborted}) {
      if (code == StatusCodeName(candidate)) {
        return Status(candidate, text("message"), text("field"));
      }
    }
  }
  return Status(StatusCode::kInternal, "malformed worker reply");
}

}  // namespace drc::operations
