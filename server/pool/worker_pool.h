#pragma once

// The supervised pool of solver worker processes.
//
// Why processes: Ipopt's MUMPS is not thread-safe, so two solves must never
// share a process. The pool runs at most two single-threaded workers, each
// an exec'd child speaking the frame protocol of frame.h on its own socket.
// HTTP (and DDS) threads never solve: they Submit and wait on the future.
//
// Threads: one supervisor ("dispatcher") thread per worker plus one sweeper
// thread. A dispatcher owns its worker process outright: it forks it (so
// that the worker's PR_SET_PDEATHSIG, which follows the forking *thread*,
// lasts exactly as long as the dispatcher), takes jobs from the shared
// queue, writes one job, and waits in ppoll on {worker socket, wake eventfd}
// until the reply, the job's deadline, a cancel or shutdown -- then kills,
// reaps and restarts the worker as needed. The protocol is strictly one job
// at a time per worker, so this is straight-line code with no per-worker
// state machine, and a stuck worker can never stall the other one. The
// sweeper fails queued jobs whose deadline passes while every worker is
// busy, so callers get their kDeadlineExceeded on time.
//
// Policies (the queue and its order, affinity and limit are JobQueue, in
// job_queue.h, tested there without processes):
// - Order: interactive jobs before batch jobs; FIFO within a priority.
// - Affinity: jobs with the same non-empty key run one at a time in
//   submission order (across priorities: a batch job blocks a later
//   interactive job of the same key), on the worker that ran the key last
//   while it is alive (waiting up to affinity_wait for it while it is busy),
//   else on any free worker.
// - Deadline: when it passes the caller gets kDeadlineExceeded at once (an
//   answer arriving later is discarded). The worker had the deadline with the
//   job and should stop by itself; if it has not answered by deadline +
//   kill_grace it is SIGKILLed and restarted. A job whose deadline passes in
//   the queue never starts.
// - Crash: the running job fails with kUnavailable ("worker 1 crashed
//   (signal 6, SIGABRT) while running job 17") and is never retried (the
//   daemon may resubmit; a job that kills workers then cannot loop). Queued
//   jobs stay queued and are served by the other worker or the replacement.
//   A job whose worker is found dead before it received the job (the write
//   failed) is requeued once at its place.
// - Restart: after a kill by the pool (deadline, cancel), at once; after an
//   unexpected death or a failed spawn, after restart_backoff doubling per
//   consecutive failure up to 5 s (a broken binary must not spin); the count
//   resets when a worker answers a job.

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace drc::pool {

/// Which queue a job waits in. Interactive jobs always start before batch
/// jobs that are waiting (affinity order excepted).
enum class JobPriority {
  kInteractive,  ///< Controller steps, tightenings: a client is waiting.
  kBatch,        ///< Experiment chunks: throughput work.
};

/// How to run the pool. Plain value type.
struct WorkerPoolOptions {
  /// Worker processes: 1 or 2 (two cores; one solve per process).
  int workers = 2;
  /// Jobs that may wait (not counting the running ones); Submit beyond it
  /// gives kResourceExhausted. At least 1.
  int queue_capacity = 64;
  /// The worker command, exec'd without a PATH search, e.g.
  /// {"/proc/self/exe", "--worker"}; argv[0] must contain a '/'. The worker
  /// finds its socket as fd 3 (kWorkerFd) and should call RunWorkerLoop.
  std::vector<std::string> worker_argv;
  /// How long past a job's deadline a worker may take to answer before it is
  /// SIGKILLed; also how long an idle worker gets to exit at shutdown. >= 0.
  std::chrono::milliseconds kill_grace{1000};
  /// Delay before restarting a worker that died unexpectedly (doubling per
  /// consecutive failure, capped at 5 s). >= 0.
  std::chrono::milliseconds restart_backoff{100};
  /// How long a job with an affinity key waits for the busy worker that ran
  /// its key last before another free worker takes it (see job_queue.h:
  /// moving a key costs a cache miss). >= 0.
  std::chrono::milliseconds affinity_wait{5};
  /// How long a new worker may take from exec to its hello. > 0.
  std::chrono::milliseconds start_timeout{10000};
  /// Each worker's address space limit (RLIMIT_AS) in bytes; 0: none. A
  /// job that exhausts it ends its worker (kWorkerExitOutOfMemory, or a
  /// crash), which is answered and restarted like any crashed worker.
  /// Sanitizer builds need 0 (ASan reserves terabytes of address space).
  std::uint64_t worker_memory_bytes = 0;
  /// Optional sink for supervision events (a worker crashed, was killed,
  /// restarted, could not start), one human-readable line each. Called from
  /// dispatcher threads without pool locks held: it must be thread-safe and
  /// must not block for long; it may not call back into the pool's
  /// Shutdown (other calls are fine).
  std::function<void(const std::string&)> log_event;

  /// Ok when the options can run; otherwise kInvalidArgument naming the
  /// field and why ("worker pool options: workers must be 1 or 2 ...").
  Status Validate() const;
};

/// What a caller submits. Plain value type.
struct JobSpec {
  /// Opaque bytes handed to the worker's handler; at most
  /// kMaxFrameBytes - kFrameHeaderBytes bytes.
  std::string payload;
  JobPriority priority = JobPriority::kInteractive;
  /// When the caller stops waiting (steady_clock). The default, max(), means
  /// no deadline: use it only for jobs that cannot hang, since a hung worker
  /// without a deadline is only recovered by Cancel or Shutdown.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  /// Jobs with the same non-empty key run in submission order and never
  /// concurrently, preferably on the same worker (e.g. a controller id, so
  /// the worker's cached controller is reused). Empty: no constraint.
  std::string affinity_key;
};

/// How a job ended. Plain value type.
struct JobOutcome {
  /// Ok, the worker handler's own failure, or the pool's:
  /// kResourceExhausted (queue full, payload too large), kDeadlineExceeded,
  /// kUnavailable (shutting down, worker crashed), kCancelled.
  Status status;
  /// The worker's reply payload (also with a handler failure); empty when
  /// the pool failed the job.
  std::string payload;
  /// Milliseconds from Submit to the start of the run (or to the failure for
  /// a job that never started).
  double queue_ms = 0;
  /// Milliseconds from the start of the run to the outcome; 0 if never run.
  double run_ms = 0;
  /// Index (0-based) of the worker that ran it; -1 if none did.
  int worker = -1;
};

/// What Submit returns: the job's id (for Cancel) and its outcome.
struct JobTicket {
  /// 0 when Submit rejected the job (the future is then already ready).
  std::uint64_t id = 0;
  /// Always becomes ready exactly once, also at Shutdown.
  std::future<JobOutcome> outcome;
};

/// A snapshot of the pool for /metrics and /readyz. Plain value type.
struct PoolStats {
  int workers_configured = 0;
  /// Workers that are running and ready (said hello), busy or not.
  int workers_alive = 0;
  int jobs_running = 0;
  int queued_interactive = 0;
  int queued_batch = 0;
  /// Replacement workers started after a death or a kill (not the first ones).
  std::uint64_t restarts_total = 0;
  /// Workers that died unexpectedly (a signal or an exit of their own).
  std::uint64_t crashes_total = 0;
  /// Workers SIGKILLed for not answering by deadline + kill_grace.
  std::uint64_t deadline_kills_total = 0;
  /// Workers SIGKILLed because their running job was cancelled.
  std::uint64_t cancel_kills_total = 0;
  /// Attempts to start a worker that failed (exec error, no hello).
  std::uint64_t spawn_failures_total = 0;
  /// Jobs answered by a worker (any handler status).
  std::uint64_t jobs_completed_total = 0;
  /// Submits refused because the queue was full.
  std::uint64_t rejected_queue_full_total = 0;
  /// Queued jobs failed because their deadline passed before they started.
  std::uint64_t expired_in_queue_total = 0;
  /// The latest crash, kill or spawn failure, human-readable; empty if none.
  std::string last_worker_event;
};

/// The pool. Thread-safe: every method may be called from any thread
/// concurrently. Never throws (except std::bad_alloc from Submit's copies).
class WorkerPool {
 public:
  /// Validates `options`, starts the workers and waits until each has said
  /// hello. kInvalidArgument for bad options; kUnavailable naming the
  /// program when a worker cannot be exec'd or does not become ready within
  /// start_timeout (e.g. argv[0] does not exist, or is not a pool worker).
  /// Nothing is left running on failure.
  static StatusOr<std::unique_ptr<WorkerPool>> Start(WorkerPoolOptions options);

  /// Shutdown(0): running jobs are killed, queued ones get kUnavailable.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues `spec` and returns at once (never waits for a worker). The
  /// future is already ready, with id 0, for: kUnavailable after Shutdown
  /// began; kResourceExhausted when queue_capacity jobs are waiting or the
  /// payload exceeds the frame limit; kDeadlineExceeded when the deadline
  /// has already passed.
  JobTicket Submit(JobSpec spec);

  /// Withdraws job `job_id`. A queued job is removed and its outcome is
  /// kCancelled at once; a running job's worker is SIGKILLed (the only way
  /// to stop a single-threaded solve), the outcome becomes kCancelled
  /// promptly (if the deadline had not already answered it) and the worker
  /// is restarted. Returns false when the job is unknown or already done.
  bool Cancel(std::uint64_t job_id);

  /// A consistent snapshot of the counters.
  PoolStats Stats() const;

  /// True while the pool accepts jobs and at least one worker is alive
  /// (false for a moment while the only worker restarts).
  bool Healthy() const;

  /// Stops the pool: new Submits get kUnavailable; queued jobs get
  /// kUnavailable at once; running jobs may finish within `grace`, after
  /// which their workers are killed and they get kUnavailable; idle workers
  /// are sent end of stream and given kill_grace to exit, then killed. All
  /// workers are reaped and all pool threads joined before it returns (at
  /// most about grace + kill_grace). Idempotent; concurrent callers wait for
  /// the first.
  void Shutdown(std::chrono::milliseconds grace);

 private:
  struct Impl;
  explicit WorkerPool(std::unique_ptr<Impl> impl);

  std::unique_ptr<Impl> impl_;
};

}  // namespace drc::pool
