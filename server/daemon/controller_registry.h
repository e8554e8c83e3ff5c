#pragma once

// The persistent controllers of drcd: each request reads the controller from
// the store, runs the solve on a worker, and writes the new state durably
// before it answers (issue 4: "a step is durable before its answer is
// sent"). Steps of one controller are serialized here and carry its id as
// the pool's affinity key, so the worker that cached it serves it again.

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "server/daemon/job_runner.h"
#include "server/store/store.h"
#include "solvers/common/status.h"

namespace drc::daemon {

/// Controller operations on behalf of an owner (the hashed bearer token).
/// Thread-safe; `store` and `runner` must outlive it.
class ControllerRegistry {
 public:
  ControllerRegistry(store::Store& store, JobRunner& runner);

  /// Reads how many controllers the store holds (for the gauge).
  Status Load();

  /// POST /v1/controllers: builds the controller on a worker (DARE,
  /// scenarios, validation), stores it, returns the Controller JSON.
  StatusOr<nlohmann::json> Create(const std::string& owner, const nlohmann::json& request,
                                  std::chrono::steady_clock::time_point deadline);
  /// GET /v1/controllers.
  StatusOr<nlohmann::json> List(const std::string& owner);
  /// GET /v1/controllers/{id}; kNotFound for another owner's id too.
  StatusOr<nlohmann::json> Get(const std::string& owner, const std::string& id);
  /// DELETE /v1/controllers/{id}.
  Status Delete(const std::string& owner, const std::string& id);
  /// POST /v1/controllers/{id}/step: the StepResponse JSON, after the new
  /// state is durable. A deadline that passes leaves the state unchanged.
  StatusOr<nlohmann::json> Step(const std::string& owner, const std::string& id, const nlohmann::json& request,
                                std::chrono::steady_clock::time_point deadline);
  /// A step on behalf of whoever owns controller `id`: for DDS, whose access
  /// control is the domain's (DDS Security), not a bearer token.
  StatusOr<nlohmann::json> StepAnyOwner(const std::string& id, const nlohmann::json& request,
                                        std::chrono::steady_clock::time_point deadline);
  /// POST /v1/controllers/{id}/reset: z(0) = x(0), k = 0; scenarios stay.
  StatusOr<nlohmann::json> Reset(const std::string& owner, const std::string& id, const nlohmann::json& request,
                                 std::chrono::steady_clock::time_point deadline);

  /// Controllers in the store.
  long long count() const { return count_.load(); }

  /// `observer(id)` runs after every successful Reset of controller `id`
  /// (the DDS endpoint forgets the controller's seq history). Set it before
  /// requests are served; it must be thread-safe and must not throw.
  void SetResetObserver(std::function<void(const std::string& id)> observer) { reset_observer_ = std::move(observer); }

 private:
  /// Runs `operation` on controller `id` of `owner` under its lock and
  /// stores the reply's state before returning the reply.
  StatusOr<nlohmann::json> Advance(const std::string& operation, const std::string& owner, const std::string& id,
                                   const nlohmann::json& request, std::chrono::steady_clock::time_point deadline);
  /// Runs a controller.step or controller.reset job for `record`, first
  /// without the stored parts (the worker may hold the controller), then
  /// with them on a cache miss; returns the reply.
  StatusOr<nlohmann::json> RunOnController(const std::string& operation, const store::ControllerRecord& record,
                                           const nlohmann::json& request,
                                           std::chrono::steady_clock::time_point deadline);
  /// Stores the reply's "state" as the next revision of `record`.
  Status WriteState(const store::ControllerRecord& record, const nlohmann::json& state);
  /// The mutex that orders the steps of controller `id`.
  std::shared_ptr<std::mutex> LockFor(const std::string& id);

  store::Store& store_;
  JobRunner& runner_;
  std::atomic<long long> count_{0};
  std::function<void(const std::string& id)> reset_observer_;
  std::mutex locks_mutex_;
  std::map<std::string, std::weak_ptr<std::mutex>> locks_;
};

}  // namespace drc::daemon
