#pragma once

// The worker side of the pool: what a solver worker process runs. drcd
// starts a worker by exec'ing WorkerPoolOptions::worker_argv with the
// worker's end of a stream socket as descriptor kWorkerFd; the worker's main
// calls RunWorkerLoop(kWorkerFd, handler) and returns its result.
//
// One job at a time, by design: the solver stack (Ipopt with MUMPS) is not
// thread-safe, so the process never runs two handlers at once and the
// handler may keep single-threaded caches (e.g. a controller's built
// problem) between jobs.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "common/status.h"

namespace drc::pool {

/// The descriptor a pool worker finds its socket on.
inline constexpr int kWorkerFd = 3;

/// Exit codes of RunWorkerLoop (and so of a worker process).
inline constexpr int kWorkerExitShutdown = 0;       ///< The daemon closed the socket.
inline constexpr int kWorkerExitStreamError = 1;    ///< I/O or protocol error on the socket.
inline constexpr int kWorkerExitNotAPoolWorker = 2; ///< `fd` is not a pool socket (run by hand?).
/// A job ran out of memory (std::bad_alloc, e.g. at the pool's RLIMIT_AS):
/// the process leaves rather than serve on with a heap in an unknown state,
/// and the pool answers the job as a crash and starts a fresh worker.
inline constexpr int kWorkerExitOutOfMemory = 4;

/// One job as the handler sees it.
struct WorkerJob {
  /// The pool's id of the job (unique within one pool's life).
  std::uint64_t id = 0;
  /// The daemon's opaque request bytes.
  std::string payload;
  /// When the daemon stops waiting (steady_clock = CLOCK_MONOTONIC, the same
  /// clock as the daemon's); time_point::max() for none. The handler should
  /// stop by then (e.g. Ipopt's intermediate callback) and return
  /// kDeadlineExceeded: a worker that has not answered by the deadline plus
  /// the pool's kill grace is SIGKILLed, losing its caches.
  std::chrono::steady_clock::time_point deadline;
};

/// The handler's answer. `payload` is passed back even when `status` is not
/// ok (e.g. problem details). At most kMaxFrameBytes - kFrameHeaderBytes
/// bytes including the status text, or the caller gets kResourceExhausted.
struct WorkerReply {
  Status status;
  std::string payload;
};

/// Handles one job. Called on the loop's (the process's only) thread. It may
/// throw: the loop turns an exception into a reply (see RunWorkerLoop).
using WorkerHandler = std::function<WorkerReply(const WorkerJob&)>;

/// Serves jobs from the pool socket `fd` until the daemon closes it: says
/// hello, then reads a job, calls `handler`, writes the reply, and repeats.
///
/// Returns kWorkerExitShutdown on a clean end of stream (the daemon shut the
/// pool down or died), kWorkerExitStreamError on an I/O or protocol error,
/// kWorkerExitNotAPoolWorker when `fd` cannot be written at all (each with a
/// line on stderr except the first), kWorkerExitOutOfMemory without a reply
/// when the handler threw std::bad_alloc. Any other handler exception
/// becomes a kInternal reply, so no exception
/// crosses the process boundary; an oversized reply becomes a
/// kResourceExhausted reply. Ignores SIGPIPE for the whole process (a write
/// to a dead daemon then fails with EPIPE instead of killing the worker).
/// The worker's death with its parent is arranged by the pool's spawner
/// (PR_SET_PDEATHSIG before exec), not here, so that the loop can also run
/// inside a test process. Call once per process; not thread-safe.
int RunWorkerLoop(int fd, const WorkerHandler& handler);

}  // namespace drc::pool
