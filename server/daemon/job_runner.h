#pragma once

// Runs one worker job and waits for it: the only way the daemon's request
// threads reach a solver (they never solve themselves).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "operations/worker_message.h"
#include "server/http/metrics.h"
#include "server/pool/worker_pool.h"
#include "common/status.h"

namespace drc::daemon {

/// Where a job runs and how long it may take.
struct JobPlacement {
  pool::JobPriority priority = pool::JobPriority::kInteractive;
  /// When the caller stops waiting; the worker's solves end by themselves
  /// before it (time limit), else the pool kills the worker.
  std::chrono::steady_clock::time_point deadline;
  /// Jobs of one controller share a key: in order, on the same worker.
  std::string affinity_key;
};

/// Submits worker jobs (operations/worker_operations.h shapes) and waits
/// for their replies. Thread-safe; `pool` and `metrics` must outlive it.
class JobRunner {
 public:
  JobRunner(pool::WorkerPool& pool, http::DrcdMetrics& metrics) : pool_(pool), metrics_(metrics) {}

  /// Runs `job` and returns the worker's reply. Failures: the job's own
  /// Status (kInvalidArgument with a pointer into "request", ...);
  /// kDeadlineExceeded when the deadline passed; kUnavailable for a full
  /// queue, a shutdown or a crashed worker (the HTTP layer answers 503 +
  /// Retry-After; the queue's kResourceExhausted is turned into it, so that
  /// kResourceExhausted keeps meaning "a content limit"); kCancelled.
  /// `job_id`, if given, receives the pool's id as soon as it is known, for
  /// Cancel from another thread (0 when the job was refused).
  StatusOr<nlohmann::json> Run(const nlohmann::json& job, const JobPlacement& placement,
                               std::atomic<std::uint64_t>* job_id = nullptr);

  /// Run for a job with binary numbers (a controller's state and
  /// scenarios); the whole reply, with its numbers. Failures as for Run.
  StatusOr<operations::WorkerMessage> RunMessage(const operations::WorkerMessage& job, const JobPlacement& placement);

  /// Runs the stateless operation `operation` ("tighten", ...) on
  /// `request_text`, the request body's text, which must be one strict JSON
  /// document (the HTTP layer parsed it): the job is written around the text,
  /// so the body's document is never copied. Failures as for Run.
  StatusOr<nlohmann::json> RunRequest(const std::string& operation, const std::string& request_text,
                                      const JobPlacement& placement);

  /// Withdraws a job started by Run (see WorkerPool::Cancel).
  bool Cancel(std::uint64_t job_id) { return pool_.Cancel(job_id); }

  /// The pool's counters, and it brings the restart counter up to date.
  pool::PoolStats Stats();

  /// When the last interactive job was submitted (the epoch of
  /// steady_clock before the first): batch work may take both workers only
  /// while interactive work is quiet.
  std::chrono::steady_clock::time_point LastInteractiveSubmit() const {
    return std::chrono::steady_clock::time_point(std::chrono::steady_clock::duration(last_interactive_.load()));
  }

  /// The metric families this runner reports into (for its callers' own
  /// timings).
  http::DrcdMetrics& metrics() { return metrics_; }

 private:
  StatusOr<operations::WorkerMessage> RunPayload(std::string payload, const std::string& operation,
                                                 const JobPlacement& placement, std::atomic<std::uint64_t>* job_id);

  pool::WorkerPool& pool_;
  http::DrcdMetrics& metrics_;
  std::atomic<std::chrono::steady_clock::rep> last_interactive_{0};
  std::mutex restarts_mutex_;
  std::uint64_t restarts_reported_ = 0;
};

}  // namespace drc::daemon
