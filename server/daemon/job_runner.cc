#include "server/daemon/job_runner.h"

#include "api/json_codec.h"

namespace drc::daemon {

namespace {

// The body of a reply, for the callers that want no numbers.
StatusOr<nlohmann::json> Body(StatusOr<operations::WorkerMessage> reply) {
  if (!reply.ok()) return reply.status();
  return std::move(reply->body);
}

}  // namespace

StatusOr<nlohmann::json> JobRunner::Run(const nlohmann::json& job, const JobPlacement& placement,
                                        std::atomic<std::uint64_t>* job_id) {
  return Body(RunPayload(job.dump(), job.value("op", "unknown"), placement, job_id));
}

StatusOr<operations::WorkerMessage> JobRunner::RunMessage(const operations::WorkerMessage& job,
                                                          const JobPlacement& placement) {
  return RunPayload(operations::EncodeWorkerMessage(job), job.body.value("op", "unknown"), placement, nullptr);
}

StatusOr<nlohmann::json> JobRunner::RunRequest(const std::string& operation, const std::string& request_text,
                                               const JobPlacement& placement) {
  std::string payload = R"({"op":)" + nlohmann::json(operation).dump() + R"(,"request":)";
  payload.reserve(payload.size() + request_text.size() + 1);
  payload += request_text;
  payload += '}';
  return Body(RunPayload(std::move(payload), operation, placement, nullptr));
}

StatusOr<operations::WorkerMessage> JobRunner::RunPayload(std::string payload, const std::string& operation,
                                               const JobPlacement& placement, std::atomic<std::uint64_t>* job_id) {
  if (placement.priority == pool::JobPriority::kInteractive) {
    last_interactive_.store(std::chrono::steady_clock::now().time_since_epoch().count());
  }
  pool::JobSpec spec;
  spec.payload = std::move(payload);
  spec.priority = placement.priority;
  spec.deadline = placement.deadline;
  spec.affinity_key = placement.affinity_key;
  pool::JobTicket ticket = pool_.Submit(std::move(spec));
  if (job_id != nullptr) job_id->store(ticket.id);
  // The pool answers every job by its deadline (it kills a worker that
  // overruns); the margin only guards against a pool bug hanging a thread.
  constexpr auto kMargin = std::chrono::seconds(30);
  if (placement.deadline != std::chrono::steady_clock::time_point::max() &&
      ticket.outcome.wait_until(placement.deadline + kMargin) != std::future_status::ready) {
    pool_.Cancel(ticket.id);
    return Status(StatusCode::kDeadlineExceeded, "the worker pool did not answer by the deadline");
  }
  pool::JobOutcome outcome = ticket.outcome.get();
  Stats();
  if (outcome.worker >= 0) {
    metrics_.worker_jobs_total.Increment(
        {std::to_string(outcome.worker), placement.priority == pool::JobPriority::kInteractive ? "interactive" : "batch"});
    metrics_.solve_duration_seconds.Observe({operation}, outcome.run_ms / 1000.0);
    metrics_.queue_wait_seconds.Observe({operation}, outcome.queue_ms / 1000.0);
  }
  if (!outcome.status.ok()) {
    const bool refused_by_pool = outcome.worker < 0 && outcome.payload.empty();
    if (refused_by_pool && outcome.status.code() == StatusCode::kResourceExhausted) {
      return Status(StatusCode::kUnavailable, "the solver queue is full; retry later");
    }
    return outcome.status;
  }
  return operations::DecodeWorkerMessage(outcome.payload, operations::WorkerMessageLimits(outcome.payload));
}

pool::PoolStats JobRunner::Stats() {
  pool::PoolStats stats = pool_.Stats();
  std::lock_guard<std::mutex> lock(restarts_mutex_);
  if (stats.restarts_total > restarts_reported_) {
    metrics_.worker_restarts_total.Increment({}, static_cast<double>(stats.restarts_total - restarts_reported_));
    restarts_reported_ = stats.restarts_total;
  }
  return stats;
}

}  // namespace drc::daemon
