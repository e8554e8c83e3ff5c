#include "server/daemon/controller_registry.h"

#include "api/json_codec.h"
#include "operations/worker_operations.h"
#include "server/http/bearer_auth.h"

namespace drc::daemon {
namespace {

// The stored spec_json holds the create request and the Controller view the
// worker computed, so that GET needs no worker.
constexpr const char* kRequestKey = "request";
constexpr const char* kViewKey = "controller";

operations::ControllerStateSnapshot Snapshot(const store::ControllerStateRecord& state) {
  return operations::ControllerStateSnapshot{state.step, state.nominal, state.has_plan, state.plan, state.adaptation};
}

// The "state" of a worker's reply, as the store keeps it.
StatusOr<store::ControllerStateRecord> StateRecord(const operations::WorkerMessage& reply) {
  auto state = reply.body.find("state");
  if (state == reply.body.end()) return Status(StatusCode::kInternal, "malformed worker reply: it has no state");
  StatusOr<operations::ControllerStateSnapshot> snapshot = operations::DecodeState(*state, reply.numbers);
  if (!snapshot.ok()) return snapshot.status();
  store::ControllerStateRecord record;
  record.step = snapshot->step;
  record.nominal = std::move(snapshot->nominal);
  record.has_plan = snapshot->has_plan;
  record.plan = std::move(snapshot->plan);
  record.adaptation = std::move(snapshot->adaptation);
  return record;
}

// An adaptive step's radius, shift and scenario source on /metrics (the
// answer is the worker's, already checked against the contract's shape).
void ObserveAdaptation(const nlohmann::json& answer, http::DrcdMetrics& metrics) {
  auto adaptation = answer.find("adaptation");
  if (adaptation == answer.end() || !adaptation->is_object()) return;
  const auto source = adaptation->find("scenario_source");
  if (source != adaptation->end() && source->is_string()) {
    metrics.adaptive_steps_total.Increment({source->get<std::string>()});
  }
  const auto shift = adaptation->find("shift");
  if (shift != adaptation->end() && shift->is_number()) metrics.adaptive_shift.Observe({}, shift->get<double>());
  const auto radius = adaptation->find("radius");
  if (radius == adaptation->end() || !radius->is_array()) return;
  double sum = 0;
  int count = 0;
  for (const nlohmann::json& value : *radius) {
    if (value.is_number() && value.get<double>() > 0) {
      sum += value.get<double>();
      ++count;
    }
  }
  if (count > 0) metrics.adaptive_radius.Observe({}, sum / count);
}

StatusOr<nlohmann::json> StoredSpec(const store::ControllerRecord& record) {
  StatusOr<nlohmann::json> spec = drc::ParseJson(record.spec_json, record.spec_json.size() + 1);
  if (!spec.ok() || !spec->is_object() || !spec->contains(kRequestKey) || !spec->contains(kViewKey)) {
    return Status(StatusCode::kInternal, "corrupt stored spec of controller " + record.id);
  }
  return spec;
}

nlohmann::json View(nlohmann::json view, const std::string& id, std::int64_t step,
                    const std::vector<double>* nominal) {
  view["id"] = id;
  view["step"] = step;
  if (nominal != nullptr) {
    view["nominal_state"] = *nominal;
  } else {
    view.erase("nominal_state");
  }
  return view;
}

// What identifies a keyed request: the operation and the body, as the
// canonical dump (nlohmann::json keeps object keys sorted, so the same
// members in another order are the same request).
std::string RequestDigest(const std::string& operation, const nlohmann::json& request) {
  return http::Sha256Hex(operation + "\n" + request.dump());
}

bool IsKeyCharacter(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
         c == '~' || c == '-';
}

}  // namespace

Status CheckIdempotencyKey(std::string_view key) {
  if (key.empty() || key.size() > 64) {
    return Status::Invalid(kIdempotencyKeyField, "Idempotency-Key must be 1 to 64 characters");
  }
  for (char c : key) {
    if (!IsKeyCharacter(c)) {
      return Status::Invalid(kIdempotencyKeyField, "Idempotency-Key may hold only A-Z a-z 0-9 . _ ~ -");
    }
  }
  return Status();
}

ControllerRegistry::ControllerRegistry(store::Store& store, JobRunner& runner, Quota controller_quota)
    : store_(store), runner_(runner), controller_quota_(std::move(controller_quota)) {}

Status ControllerRegistry::Load() {
  StatusOr<std::int64_t> all = store_.CountAllControllers();
  if (!all.ok()) return all.status();
  count_ = static_cast<long long>(*all);
  return Status();
}

StatusOr<nlohmann::json> ControllerRegistry::Create(const std::string& owner, const nlohmann::json& request,
                                                    std::chrono::steady_clock::time_point deadline) {
  // Checked before the worker's (costly) build; the store checks again.
  if (Status quota = store_.CheckControllerQuota(owner, controller_quota_.limit); !quota.ok()) {
    return quota.code() == StatusCode::kQuotaExceeded ? controller_quota_.Rejected(quota) : quota;
  }
  StatusOr<operations::WorkerMessage> reply = runner_.RunMessage(
      {{{"op", "controller.create"}, {"request", request}}, {}}, {pool::JobPriority::kInteractive, deadline, ""});
  if (!reply.ok()) return reply.status();
  store::ControllerRecord draft;
  draft.owner = owner;
  const nlohmann::json& body = reply->body;
  if (!body.contains("scenarios") || !body.contains("controller")) {
    return Status(StatusCode::kInternal, "malformed controller.create reply: no scenarios or controller");
  }
  StatusOr<operations::ScenarioMatrix> scenarios = operations::DecodeScenarioMatrix(body.at("scenarios"), reply->numbers);
  if (!scenarios.ok()) return scenarios.status();
  draft.scenario_rows = scenarios->rows;
  draft.scenario_cols = scenarios->cols;
  draft.scenarios = std::move(scenarios->values);
  draft.spec_json = nlohmann::json{{kRequestKey, request}, {kViewKey, body.at("controller")}}.dump();
  StatusOr<store::ControllerStateRecord> state = StateRecord(*reply);
  if (!state.ok()) return state.status();
  draft.state = *state;
  StatusOr<store::ControllerRecord> stored = store_.CreateController(draft, controller_quota_.limit);
  if (!stored.ok()) {
    return stored.status().code() == StatusCode::kQuotaExceeded ? controller_quota_.Rejected(stored.status())
                                                                 : stored.status();
  }
  ++count_;
  return View(body.at("controller"), stored->id, stored->state.step, &stored->state.nominal);
}

StatusOr<nlohmann::json> ControllerRegistry::List(const std::string& owner) {
  StatusOr<std::vector<store::ControllerSummary>> summaries = store_.ListControllers(owner);
  if (!summaries.ok()) return summaries.status();
  nlohmann::json controllers = nlohmann::json::array();
  for (const store::ControllerSummary& summary : *summaries) {
    store::ControllerRecord record;
    record.id = summary.id;
    record.spec_json = summary.spec_json;
    StatusOr<nlohmann::json> spec = StoredSpec(record);
    if (!spec.ok()) return spec.status();
    controllers.push_back(View((*spec)[kViewKey], summary.id, summary.step, nullptr));
  }
  return nlohmann::json{{"controllers", controllers}};
}

StatusOr<nlohmann::json> ControllerRegistry::Get(const std::string& owner, const std::string& id) {
  return ViewOf(owner, id, false);
}

StatusOr<nlohmann::json> ControllerRegistry::Describe(const std::string& owner, const std::string& id) {
  return ViewOf(owner, id, true);
}

StatusOr<nlohmann::json> ControllerRegistry::ViewOf(const std::string& owner, const std::string& id,
                                                     bool with_body) {
  StatusOr<store::ControllerRecord> record = store_.GetController(id, owner);
  if (!record.ok()) return record.status();
  StatusOr<nlohmann::json> spec = StoredSpec(*record);
  if (!spec.ok()) return spec.status();
  nlohmann::json view = View((*spec)[kViewKey], id, record->state.step, &record->state.nominal);
  if (with_body) {
    // The create request is the controller body plus the daemon's deadline_ms.
    nlohmann::json body = (*spec)[kRequestKey];
    if (body.is_object()) body.erase("deadline_ms");
    view["body"] = std::move(body);
  }
  return view;
}

Status ControllerRegistry::Delete(const std::string& owner, const std::string& id) {
  std::shared_ptr<std::mutex> lock = LockFor(id);
  std::lock_guard<std::mutex> guard(*lock);
  DRC_RETURN_IF_ERROR(store_.DeleteController(id, owner));
  --count_;
  if (event_hub_ != nullptr) event_hub_->PublishDeleted(id);
  return Status();
}

StatusOr<nlohmann::json> ControllerRegistry::Step(const std::string& owner, const std::string& id,
                                                  const nlohmann::json& request,
                                                  std::chrono::steady_clock::time_point deadline) {
  StatusOr<ControllerAnswer> answer = IdempotentStep(owner, id, request, deadline, std::nullopt);
  if (!answer.ok()) return answer.status();
  return std::move(answer->body);
}

StatusOr<ControllerAnswer> ControllerRegistry::IdempotentStep(const std::string& owner, const std::string& id,
                                                              const nlohmann::json& request,
                                                              std::chrono::steady_clock::time_point deadline,
                                                              const std::optional<std::string>& idempotency_key) {
  return Advance("controller.step", owner, id, request, deadline, idempotency_key,
                 [](const operations::WorkerMessage& reply) -> StatusOr<nlohmann::json> {
                   auto response = reply.body.find("response");
                   if (response == reply.body.end()) return Status(StatusCode::kInternal, "malformed worker reply: no response");
                   return *response;
                 });
}

StatusOr<nlohmann::json> ControllerRegistry::StepAnyOwner(const std::string& id, const nlohmann::json& request,
                                                         std::chrono::steady_clock::time_point deadline) {
  StatusOr<std::string> owner = store_.ControllerOwner(id);
  if (!owner.ok()) return owner.status();
  return Step(*owner, id, request, deadline);
}

StatusOr<nlohmann::json> ControllerRegistry::Reset(const std::string& owner, const std::string& id,
                                                   const nlohmann::json& request,
                                                   std::chrono::steady_clock::time_point deadline) {
  StatusOr<ControllerAnswer> answer = IdempotentReset(owner, id, request, deadline, std::nullopt);
  if (!answer.ok()) return answer.status();
  return std::move(answer->body);
}

StatusOr<ControllerAnswer> ControllerRegistry::IdempotentReset(const std::string& owner, const std::string& id,
                                                               const nlohmann::json& request,
                                                               std::chrono::steady_clock::time_point deadline,
                                                               const std::optional<std::string>& idempotency_key) {
  StatusOr<ControllerAnswer> answer =
      Advance("controller.reset", owner, id, request, deadline, idempotency_key,
              [&id](const operations::WorkerMessage& reply) -> StatusOr<nlohmann::json> {
                StatusOr<store::ControllerStateRecord> state = StateRecord(reply);
                if (!state.ok()) return state.status();
                auto controller = reply.body.find("controller");
                if (controller == reply.body.end()) return Status(StatusCode::kInternal, "malformed worker reply: no controller");
                return View(*controller, id, state->step, &state->nominal);
              });
  // A replayed reset was not applied now: what observes resets saw it when it was.
  if (answer.ok() && !answer->replayed && reset_observer_) reset_observer_(id);
  return answer;
}

StatusOr<ControllerAnswer> ControllerRegistry::Advance(
    const std::string& operation, const std::string& owner, const std::string& id, const nlohmann::json& request,
    std::chrono::steady_clock::time_point deadline, const std::optional<std::string>& idempotency_key,
    const std::function<StatusOr<nlohmann::json>(const operations::WorkerMessage& reply)>& answer_of) {
  if (idempotency_key.has_value()) DRC_RETURN_IF_ERROR(CheckIdempotencyKey(*idempotency_key));
  const auto start = std::chrono::steady_clock::now();
  std::shared_ptr<std::mutex> lock = LockFor(id);
  std::lock_guard<std::mutex> guard(*lock);
  // This process's steps of the controller queue on its mutex above; the
  // lease orders them with other replicas' on the same store (a replica
  // without it waits here until the one stepping it is done).
  StatusOr<std::unique_ptr<store::ControllerLease>> lease = store_.LeaseController(id, deadline);
  if (!lease.ok()) return lease.status();
  StatusOr<store::ControllerStateRecord> state = store_.GetControllerState(id, owner);
  if (!state.ok()) return state.status();
  std::optional<store::StoredAnswer> keyed;
  if (idempotency_key.has_value()) {
    // Under the controller's lock, so that two repeats racing each other
    // cannot both miss the answer and step twice.
    StatusOr<std::optional<store::StoredAnswer>> stored = store_.FindAnswer(id, owner, *idempotency_key);
    if (!stored.ok()) return stored.status();
    const std::string digest = RequestDigest(operation, request);
    if (stored->has_value()) {
      if ((*stored)->request_digest != digest) {
        return Status::Invalid(kIdempotencyKeyField,
                               "this Idempotency-Key was used for another request on this controller");
      }
      StatusOr<nlohmann::json> body =
          drc::ParseJson((*stored)->answer_json, (*stored)->answer_json.size() + 1);
      if (!body.ok()) return Status(StatusCode::kInternal, "corrupt stored answer of controller " + id);
      return ControllerAnswer{std::move(*body), true};
    }
    keyed = store::StoredAnswer{*idempotency_key, digest, ""};
  }
  StatusOr<operations::WorkerMessage> reply = RunOnController(operation, id, owner, *state, request, deadline);
  if (!reply.ok()) return reply.status();
  StatusOr<nlohmann::json> body = answer_of(*reply);
  if (!body.ok()) return body.status();
  if (keyed.has_value()) keyed->answer_json = body->dump();
  const auto write_start = std::chrono::steady_clock::now();
  DRC_RETURN_IF_ERROR(WriteState(id, owner, state->revision, *reply, keyed.has_value() ? &*keyed : nullptr));
  const auto end = std::chrono::steady_clock::now();
  http::DrcdMetrics& metrics = runner_.metrics();
  metrics.store_write_seconds.Observe({operation}, std::chrono::duration<double>(end - write_start).count());
  metrics.controller_operation_duration_seconds.Observe({operation},
                                                        std::chrono::duration<double>(end - start).count());
  ObserveAdaptation(*body, metrics);
  if (event_hub_ != nullptr) {
    if (operation == "controller.step") {
      event_hub_->PublishStep(id, request.value("x", nlohmann::json::array()), *body);
    } else {
      event_hub_->PublishReset(id, *body);
    }
  }
  return ControllerAnswer{std::move(*body), false};
}

StatusOr<operations::WorkerMessage> ControllerRegistry::RunOnController(
    const std::string& operation, const std::string& id, const std::string& owner,
    const store::ControllerStateRecord& stored_state, const nlohmann::json& request,
    std::chrono::steady_clock::time_point deadline) {
  const operations::ControllerStateSnapshot state = Snapshot(stored_state);
  operations::WorkerMessage job;
  job.body = {{"op", operation}, {"request", request}, {"controller_id", id}, {"revision", stored_state.revision}};
  if (operation == "controller.step") job.body["state_digest"] = operations::StateDigest(state);
  const JobPlacement placement{pool::JobPriority::kInteractive, deadline, id};
  StatusOr<operations::WorkerMessage> reply = runner_.RunMessage(job, placement);
  if (!reply.ok() || !reply->body.value("cache_miss", false)) return reply;
  // The worker lacks them: the spec and scenarios from the store (the
  // state stays the one read under this controller's lock).
  StatusOr<store::ControllerRecord> record = store_.GetController(id, owner);
  if (!record.ok()) return record.status();
  StatusOr<nlohmann::json> spec = StoredSpec(*record);
  if (!spec.ok()) return spec.status();
  job.body.erase("state_digest");
  if (operation == "controller.step") job.body["state"] = operations::EncodeState(state, &job.numbers);
  job.body["spec_json"] = (*spec)[kRequestKey].dump();
  job.body["scenarios"] = operations::EncodeScenarioMatrix(
      operations::ScenarioMatrix{static_cast<int>(record->scenario_rows), static_cast<int>(record->scenario_cols),
                                 std::move(record->scenarios)},
      &job.numbers);
  return runner_.RunMessage(job, placement);
}

Status ControllerRegistry::WriteState(const std::string& id, const std::string& owner, std::int64_t revision,
                                      const operations::WorkerMessage& reply, const store::StoredAnswer* answer) {
  StatusOr<store::ControllerStateRecord> next = StateRecord(reply);
  if (!next.ok()) return next.status();
  return store_.UpdateControllerState(id, owner, revision, *next, answer).status();
}

std::shared_ptr<std::mutex> ControllerRegistry::LockFor(const std::string& id) {
  std::lock_guard<std::mutex> guard(locks_mutex_);
  std::shared_ptr<std::mutex> lock = locks_[id].lock();
  if (!lock) {
    lock = std::make_shared<std::mutex>();
    locks_[id] = lock;
  }
  // Drop entries of controllers nobody is stepping, so the map stays small.
  for (auto it = locks_.begin(); it != locks_.end();) {
    it = it->second.expired() ? locks_.erase(it) : std::next(it);
  }
  return lock;
}

}  // namespace drc::daemon
