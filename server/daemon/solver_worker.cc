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
    // The payload is the daemon's own message; a malformed one is its bug.
    StatusOr<operations::WorkerMessage> message =
        operations::DecodeWorkerMessage(job.payload, operations::WorkerMessageLimits(job.payload));
    if (!message.ok()) return {message.status(), ""};
    if (job.deadline != std::chrono::steady_clock::time_point::max()) {
      const auto left = std::chrono::duration<double, std::milli>(job.deadline - std::chrono::steady_clock::now());
      message->body["deadline_ms"] = std::max(0.0, left.count());
    }
    StatusOr<operations::WorkerMessage> result = operations::RunWorkerOperation(state, *message);
    if (!result.ok()) return {result.status(), ""};
    return {Status(), operations::EncodeWorkerMessage(*result)};
  });
}

}  // namespace drc::daemon
