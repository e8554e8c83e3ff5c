#include "operations/worker_operations.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <initializer_list>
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

// The reference-holding JSON of a message must have exactly `keys`.
bool HasExactly(const json& value, std::initializer_list<const char*> keys) {
  if (!value.is_object() || value.size() != keys.size()) return false;
  for (const char* key : keys) {
    if (!value.contains(key)) return false;
  }
  return true;
}

// The controller fields of a step or reset job.
struct ControllerJob {
  std::string id;
  std::int64_t revision = 0;
  std::optional<StoredController> stored;
  std::optional<ControllerStateSnapshot> state;
  std::optional<std::uint64_t> state_digest;  // instead of the state: the worker may hold it
};

StatusOr<ControllerJob> ReadControllerJob(const WorkerMessage& message, bool state_required) {
  const json& value = message.body;
  ControllerJob job;
  api::json_reader::DecodeContext context(api::json_reader::NumberPolicy::kFinite);
  Reader reader(&value, "", &context);
  reader.Required("controller_id").ReadString(&job.id);
  reader.Required("revision").ReadInteger(&job.revision, api::json_reader::IntegerRange{0, INT64_MAX});
  if (reader.Has("spec_json") != reader.Has("scenarios")) {
    reader.Field(reader.Has("spec_json") ? "scenarios" : "spec_json").Fail("is required with the other stored part");
  }
  std::string spec_json;
  if (reader.Has("spec_json")) reader.Field("spec_json").ReadString(&spec_json);
  if (state_required && reader.Has("state") == reader.Has("state_digest")) {
    reader.Field("state").Fail("a step needs exactly one of state and state_digest");
  }
  if (context.failed()) return BadJob(context.status());
  if (auto digest = value.find("state_digest"); digest != value.end()) {
    if (!digest->is_number_unsigned()) return BadJob(Status::Invalid("/state_digest", "must be a 64-bit digest"));
    job.state_digest = digest->get<std::uint64_t>();
  }
  if (auto state = value.find("state"); state != value.end()) {
    StatusOr<ControllerStateSnapshot> decoded = DecodeState(*state, message.numbers);
    if (!decoded.ok()) return decoded.status();
    job.state = std::move(*decoded);
  }
  if (auto scenarios = value.find("scenarios"); scenarios != value.end()) {
    StatusOr<ScenarioMatrix> matrix = DecodeScenarioMatrix(*scenarios, message.numbers);
    if (!matrix.ok()) return matrix.status();
    job.stored = StoredController{std::move(spec_json), std::move(*matrix)};
  }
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

StatusOr<WorkerMessage> RunCreate(const json& job, const Job& envelope) {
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
  WorkerMessage reply;
  reply.body = json::object({{"controller", api::Encode(built->view)}});
  reply.body["scenarios"] = EncodeScenarioMatrix(built->scenarios, &reply.numbers);
  reply.body["state"] = EncodeState(built->state, &reply.numbers);
  return reply;
}

const json kCacheMiss = json::object({{"cache_miss", true}});

StatusOr<WorkerMessage> RunStep(WorkerState& worker, const WorkerMessage& job, const Job& envelope) {
  StatusOr<api::StepRequest> request = api::DecodeStepRequest(*envelope.request);
  if (!request.ok()) return request.status();
  StatusOr<ControllerJob> controller = ReadControllerJob(job, /*state_required=*/true);
  if (!controller.ok()) return controller.status();
  const bool held = controller->state_digest.has_value() &&
                    worker.controllers.Holds(controller->id, controller->revision, *controller->state_digest);
  const bool buildable = controller->stored.has_value() || worker.controllers.Contains(controller->id);
  if (!held && (!controller->state.has_value() || !buildable)) return WorkerMessage{kCacheMiss, {}};
  StatusOr<StepOutcome> outcome = worker.controllers.Step(
      controller->id, controller->revision, controller->stored ? &*controller->stored : nullptr,
      held ? nullptr : &*controller->state, ToEigen(request->x), envelope.deadline);
  if (!outcome.ok()) return outcome.status();
  WorkerMessage reply;
  reply.body = json::object({{"response", api::Encode(outcome->response)},
                             {"rebuilt", outcome->rebuilt},
                             {"restored", outcome->restored}});
  reply.body["state"] = EncodeState(outcome->state, &reply.numbers);
  return reply;
}

StatusOr<WorkerMessage> RunReset(WorkerState& worker, const WorkerMessage& job, const Job& envelope) {
  StatusOr<api::ResetRequest> request = api::DecodeResetRequest(*envelope.request);
  if (!request.ok()) return request.status();
  StatusOr<ControllerJob> controller = ReadControllerJob(job, /*state_required=*/false);
  if (!controller.ok()) return controller.status();
  if (!controller->stored && !worker.controllers.Contains(controller->id)) return WorkerMessage{kCacheMiss, {}};
  StatusOr<ResetOutcome> outcome =
      worker.controllers.Reset(controller->id, controller->revision,
                               controller->stored ? &*controller->stored : nullptr, ToEigen(request->initial_state));
  if (!outcome.ok()) return outcome.status();
  WorkerMessage reply;
  reply.body = json::object({{"controller", api::Encode(outcome->controller)}});
  reply.body["state"] = EncodeState(outcome->state, &reply.numbers);
  return reply;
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
  reader.Field("trajectory_values").ReadInteger(&options.trajectory_values, api::json_reader::kNonNegativeInteger);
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

StatusOr<ScenarioMatrix> DecodeScenarioMatrix(const json& value, const std::vector<double>& numbers) {
  if (!HasExactly(value, {"rows", "cols", "values"}) || !value.at("rows").is_number_unsigned() ||
      !value.at("cols").is_number_unsigned() || value.at("rows").get<std::uint64_t>() > INT32_MAX ||
      value.at("cols").get<std::uint64_t>() > INT32_MAX) {
    return Status(StatusCode::kInternal, "malformed worker message: scenarios is not {rows, cols, values}");
  }
  ScenarioMatrix matrix;
  matrix.rows = value.at("rows").get<int>();
  matrix.cols = value.at("cols").get<int>();
  StatusOr<std::vector<double>> values = ReadNumbers(value.at("values"), numbers, "scenarios/values");
  if (!values.ok()) return values.status();
  matrix.values = std::move(*values);
  return matrix;
}

json EncodeScenarioMatrix(const ScenarioMatrix& matrix, std::vector<double>* numbers) {
  return json::object({{"rows", matrix.rows}, {"cols", matrix.cols}, {"values", AppendNumbers(matrix.values, numbers)}});
}

StatusOr<WorkerMessage> RunWorkerOperation(WorkerState& worker, const WorkerMessage& message) {
  const json& job = message.body;
  StatusOr<Job> envelope = ReadJob(job);
  if (!envelope.ok()) return envelope.status();
  if (envelope->deadline && envelope->seconds_left <= 0) {
    return Status(StatusCode::kDeadlineExceeded, "the job's deadline passed before it started");
  }
  const std::string& op = envelope->op;
  if (IsJsonOperation(op)) {
    StatusOr<json> answer =
        op == "solve" && envelope->deadline
            ? RunJsonOperation(worker.service, op, WithTimeLimit(*envelope->request, envelope->seconds_left))
            : RunJsonOperation(worker.service, op, *envelope->request);
    if (!answer.ok()) return answer.status();
    return WorkerMessage{std::move(*answer), {}};
  }
  StatusOr<WorkerMessage> answer = BadJob(Status::Invalid("/op", "unknown operation '" + op + "'"));
  if (op == "controller.create") answer = RunCreate(job, *envelope);
  if (op == "controller.step") answer = RunStep(worker, message, *envelope);
  if (op == "controller.reset") answer = RunReset(worker, message, *envelope);
  if (op == "experiment.chunk") {
    StatusOr<json> chunk = RunChunk(job, *envelope);
    if (!chunk.ok()) return chunk.status();
    answer = WorkerMessage{std::move(*chunk), {}};
  }
  // JSON operations pass the same guard inside RunJsonOperation.
  if (answer.ok()) {
    DRC_RETURN_IF_ERROR(api::RequireFiniteNumbers(answer->body));
    for (double number : answer->numbers) {
      if (!std::isfinite(number)) return Status(StatusCode::kInternal, "a worker answer held a number that is not finite");
    }
  }
  return answer;
}

json EncodeState(const ControllerStateSnapshot& state, std::vector<double>* numbers) {
  json encoded = json::object({{"step", state.step}, {"has_plan", state.has_plan}});
  encoded["nominal"] = AppendNumbers(state.nominal, numbers);
  encoded["plan"] = AppendNumbers(state.plan, numbers);
  encoded["adaptation"] = AppendNumbers(state.adaptation, numbers);
  return encoded;
}

StatusOr<ControllerStateSnapshot> DecodeState(const json& value, const std::vector<double>& numbers) {
  if (!HasExactly(value, {"step", "nominal", "has_plan", "plan", "adaptation"}) || !value.at("step").is_number_unsigned() ||
      value.at("step").get<std::uint64_t>() > INT32_MAX || !value.at("has_plan").is_boolean()) {
    return Status(StatusCode::kInternal, "malformed worker message: state is not {step, nominal, has_plan, plan, adaptation}");
  }
  ControllerStateSnapshot state;
  state.step = value.at("step").get<std::int64_t>();
  state.has_plan = value.at("has_plan").get<bool>();
  StatusOr<std::vector<double>> nominal = ReadNumbers(value.at("nominal"), numbers, "state/nominal");
  if (!nominal.ok()) return nominal.status();
  if (nominal->empty()) return Status(StatusCode::kInternal, "malformed worker message: state/nominal is empty");
  StatusOr<std::vector<double>> plan = ReadNumbers(value.at("plan"), numbers, "state/plan");
  if (!plan.ok()) return plan.status();
  StatusOr<std::vector<double>> adaptation = ReadNumbers(value.at("adaptation"), numbers, "state/adaptation");
  if (!adaptation.ok()) return adaptation.status();
  state.nominal = std::move(*nominal);
  state.plan = std::move(*plan);
  state.adaptation = std::move(*adaptation);
  return state;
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
