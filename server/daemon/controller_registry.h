#pragma once

// The persistent controllers of drcd: each request reads the controller from
// the store, runs the solve on a worker, and writes the new state durably
// before it answers: a step is durable before its answer is sent, so a
// client that saw an answer never sees that step lost by a crash. Steps of
// one controller are serialized here (a mutex per id) and, across replicas
// on one store, by the store's lease of the controller; they carry its id
// as the pool's affinity key, so the worker that cached it serves it again.
// A step of a controller that another replica stepped last finds its
// worker's cached state stale (the state digest differs) and sends the
// stored state, so replicas may take turns at any step.

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "server/daemon/controller_events.h"
#include "server/daemon/job_runner.h"
#include "server/daemon/quota.h"
#include "server/store/store.h"
#include "common/status.h"

namespace drc::daemon {

/// The JSON pointer that names the Idempotency-Key header in problems.
inline constexpr const char* kIdempotencyKeyField = "/headers/idempotency-key";

/// kInvalidArgument at kIdempotencyKeyField unless `key` is 1..64
/// characters of A-Z a-z 0-9 . _ ~ - (the contract's pattern).
Status CheckIdempotencyKey(std::string_view key);

/// The answer of a step or reset: its body, and whether it is the stored
/// answer of an earlier request with the same Idempotency-Key (replayed:
/// no step was taken for this request).
struct ControllerAnswer {
  nlohmann::json body;
  bool replayed = false;
};

/// Controller operations on behalf of an owner (the hashed bearer token).
/// Thread-safe; `store` and `runner` must outlive it.
class ControllerRegistry {
 public:
  /// `controller_quota` limits the controllers per owner (0: no limit).
  ControllerRegistry(store::Store& store, JobRunner& runner, Quota controller_quota = {});

  /// Reads how many controllers the store holds (for the gauge).
  Status Load();

  /// POST /v1/controllers: builds the controller on a worker (DARE,
  /// scenarios, validation), stores it, returns the Controller JSON.
  /// kQuotaExceeded when the owner has its quota of controllers (checked
  /// before the worker runs, and again in the storing transaction).
  StatusOr<nlohmann::json> Create(const std::string& owner, const nlohmann::json& request,
                                  std::chrono::steady_clock::time_point deadline);
  /// GET /v1/controllers.
  StatusOr<nlohmann::json> List(const std::string& owner);
  /// GET /v1/controllers/{id}; kNotFound for another owner's id too.
  StatusOr<nlohmann::json> Get(const std::string& owner, const std::string& id);
  /// The Controller JSON (as Get) plus "body": the create request's
  /// controller fields (without deadline_ms), as the events stream's first
  /// event shows it.
  StatusOr<nlohmann::json> Describe(const std::string& owner, const std::string& id);
  /// DELETE /v1/controllers/{id}.
  Status Delete(const std::string& owner, const std::string& id);
  /// POST /v1/controllers/{id}/step: the StepResponse JSON, after the new
  /// state is durable. A deadline that passes leaves the state unchanged,
  /// also one that passes while another replica holds the controller's
  /// lease (kUnavailable).
  StatusOr<nlohmann::json> Step(const std::string& owner, const std::string& id, const nlohmann::json& request,
                                std::chrono::steady_clock::time_point deadline);
  /// A step on behalf of whoever owns controller `id`: for DDS, whose access
  /// control is the domain's (DDS Security), not a bearer token.
  StatusOr<nlohmann::json> StepAnyOwner(const std::string& id, const nlohmann::json& request,
                                        std::chrono::steady_clock::time_point deadline);
  /// For DDS: whether this process answers controller `id`'s measurements
  /// (Store::ClaimAnswering: false when another replica does).
  StatusOr<bool> Answers(const std::string& id) { return store_.ClaimAnswering(id); }
  /// POST /v1/controllers/{id}/reset: z(0) = x(0), k = 0; scenarios stay.
  StatusOr<nlohmann::json> Reset(const std::string& owner, const std::string& id, const nlohmann::json& request,
                                 std::chrono::steady_clock::time_point deadline);

  /// Step with an optional Idempotency-Key. With a key: when the store holds
  /// an answer under it for this controller, a request identical to the one
  /// that produced it (operation and body) gets that answer, replayed, and
  /// no step is taken; another request is kInvalidArgument at
  /// kIdempotencyKeyField. Otherwise the step runs and its answer is stored
  /// under the key in the transaction that stores its state. Only answers
  /// of successful steps are stored: a failed step changed nothing, and its
  /// repeat runs it again.
  StatusOr<ControllerAnswer> IdempotentStep(const std::string& owner, const std::string& id,
                                            const nlohmann::json& request,
                                            std::chrono::steady_clock::time_point deadline,
                                            const std::optional<std::string>& idempotency_key);
  /// Reset with an optional Idempotency-Key (as IdempotentStep).
  StatusOr<ControllerAnswer> IdempotentReset(const std::string& owner, const std::string& id,
                                             const nlohmann::json& request,
                                             std::chrono::steady_clock::time_point deadline,
                                             const std::optional<std::string>& idempotency_key);

  /// Controllers in the store.
  long long count() const { return count_.load(); }

  /// `observer(id)` runs after every reset applied to controller `id`
  /// (Reset or IdempotentReset; not a replayed one)
  /// (the DDS endpoint forgets the controller's seq history). Set it before
  /// requests are served; it must be thread-safe and must not throw.
  void SetResetObserver(std::function<void(const std::string& id)> observer) { reset_observer_ = std::move(observer); }
  /// `hub` (which must outlive this registry; null: none) receives every
  /// step and reset applied (not replayed ones), under the controller's
  /// lock so that its events are in step order, and every delete. Set it
  /// before requests are served.
  void SetEventHub(ControllerEventHub* hub) { event_hub_ = hub; }

 private:
  /// The Controller JSON of `id` (Get), with the creation body when
  /// `with_body` (Describe).
  StatusOr<nlohmann::json> ViewOf(const std::string& owner, const std::string& id, bool with_body);
  /// Runs `operation` on controller `id` of `owner` under its lock, turns
  /// the worker's reply into the answer with `answer_of`, and stores the
  /// reply's state (and, with a key, the answer) before returning it; a
  /// keyed repeat is answered from the store (see IdempotentStep).
  StatusOr<ControllerAnswer> Advance(
      const std::string& operation, const std::string& owner, const std::string& id,
      const nlohmann::json& request, std::chrono::steady_clock::time_point deadline,
      const std::optional<std::string>& idempotency_key,
      const std::function<StatusOr<nlohmann::json>(const operations::WorkerMessage& reply)>& answer_of);
  /// Runs a controller.step or controller.reset job for controller `id`
  /// at `stored_state`: first with only the digest of the stored state (a
  /// step) and without the stored parts, since the worker that stepped the
  /// controller last holds them; on a cache miss again with the state, and
  /// the spec and scenarios read from the store. Returns the reply.
  StatusOr<operations::WorkerMessage> RunOnController(const std::string& operation, const std::string& id,
                                                      const std::string& owner,
                                                      const store::ControllerStateRecord& stored_state,
                                                      const nlohmann::json& request,
                                                      std::chrono::steady_clock::time_point deadline);
  /// Stores the reply's "state" as the revision after `revision` of
  /// controller `id`, with `answer` when not null.
  Status WriteState(const std::string& id, const std::string& owner, std::int64_t revision,
                    const operations::WorkerMessage& reply, const store::StoredAnswer* answer);
  /// The mutex that orders the steps of controller `id`.
  std::shared_ptr<std::mutex> LockFor(const std::string& id);

  store::Store& store_;
  JobRunner& runner_;
  const Quota controller_quota_;
  std::atomic<long long> count_{0};
  std::function<void(const std::string& id)> reset_observer_;
  ControllerEventHub* event_hub_ = nullptr;
  std::mutex locks_mutex_;
  std::map<std::string, std::weak_ptr<std::mutex>> locks_;
};

}  // namespace drc::daemon
