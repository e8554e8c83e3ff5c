#include "server/daemon/solver_worker.h"

#include <algorithm>
#include <chrono>

#include "api/json_codec.h"
#include "operations/worker_operations.h"
#include "server/pool/worker_loop.h"

namespace drc::daemon {

int RunSolverWorker() {
  operations::WorkerState state;
  return pool::RunWorkerLoop(pool::kWorkerFd, [&state](const pool::WorkerJob& job) -> pool::WorkerReply {
    // The payload is the daemon's own JSON; a parse failure is its bug. The
    // job object wraps the request, one level deeper than the adapter saw
    // it, and carries arrays (stored scenarios) longer than any request's.
    drc::JsonLimits limits;
    limits.max_bytes = job.payload.size() + 1;
    limits.max_depth = drc::kMaxJsonDepth + 1;
    StatusOr<nlohmann::json> parsed = drc::ParseJson(job.payload, limits);
    if (!parsed.ok()) return {Status(StatusCode::kInternal, "malformed job: " + parsed.status().message()), ""};
    nlohmann::json request = std::move(*parsed);
    if (job.deadline != std::chrono::steady_clock::time_point::max()) {
      const auto left = std::chrono::duration<double, std::milli>(job.deadline - std::chrono::steady_clock::now());
      request["deadline_ms"] = std::max(0.0, left.count());
    }
    StatusOr<nlohmann::json> result = operations::RunWorkerOperation(state, request);
    if (!result.ok()) return {result.status(), ""};
    return {Status(), result->dump()};
  });
}

}  // namespace drc::daemon
