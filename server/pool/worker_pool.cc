// WorkerPool: the supervisor threads around JobQueue (job_queue.h decides
// which job runs where; this file forks, feeds, times, kills and restarts the
// workers). It stays one file past 600 lines because the dispatcher's states
// (spawn, wait, run, kill, restart) share one lock discipline and one set of
// counters, which reads best in one place.

#include "server/pool/worker_pool.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>

#include "server/pool/frame.h"
#include "server/pool/job_queue.h"
#include "server/pool/posix_util.h"
#include "server/pool/worker_process.h"

namespace drc::pool {
namespace {

constexpr int kMaxWorkers = 2;
// Consecutive unexpected deaths double the restart delay up to this.
constexpr std::chrono::milliseconds kMaxRestartBackoff{5000};
// How long a worker whose socket closed gets to finish dying before it is
// SIGKILLed; it is normally already dead, and waiting gets its real status.
constexpr std::chrono::milliseconds kCrashReapWait{200};
// A reply that has begun to arrive must arrive within this (or by the kill
// time, if earlier); a worker stuck mid-write is treated as broken.
constexpr std::chrono::seconds kReplyReadTimeout{10};

JobTicket ReadyTicket(Status status) {
  std::promise<JobOutcome> promise;
  JobOutcome outcome;
  outcome.status = std::move(status);
  promise.set_value(std::move(outcome));
  return JobTicket{0, promise.get_future()};
}

std::string Ms(double ms) { return std::to_string(static_cast<long long>(ms + 0.5)) + " ms"; }

}  // namespace

Status WorkerPoolOptions::Validate() const {
  auto reject = [](std::string reason) { return Status(StatusCode::kInvalidArgument, "worker pool options: " + reason); };
  if (workers < 1 || workers > kMaxWorkers) {
    return reject("workers must be 1 or 2 (one single-threaded solver per core), got " + std::to_string(workers));
  }
  if (queue_capacity < 1) return reject("queue_capacity must be at least 1, got " + std::to_string(queue_capacity));
  if (worker_argv.empty()) return reject("worker_argv is empty");
  if (worker_argv[0].find('/') == std::string::npos) {
    return reject("worker_argv[0] must be a path containing '/' (no PATH search), got '" + worker_argv[0] + "'");
  }
  if (kill_grace.count() < 0) return reject("kill_grace must not be negative");
  if (restart_backoff.count() < 0) return reject("restart_backoff must not be negative");
  if (start_timeout.count() <= 0) return reject("start_timeout must be positive");
  if (affinity_wait.count() < 0) return reject("affinity_wait must not be negative");
  return Status();
}

struct WorkerPool::Impl {
  using Job = PendingJob;
  using JobPtr = PendingJobPtr;

  // One worker process and its dispatcher thread. The thread and the
  // eventfd are set up before any thread runs; the rest is guarded by mu.
  // Whether the worker is alive and what it runs is kept by `queue`.
  struct Slot {
    int index = 0;
    int wake_fd = -1;  // eventfd: "look at the shared state again"
    std::thread thread;
    bool idle = false;              // the dispatcher sleeps waiting for work
    bool cancel_requested = false;  // Cancel() of the job it runs
  };

  enum class WaitResult { kJob, kWorkerGone, kStop };
  enum class RunResult { kWorkerHealthy, kWorkerKilled, kWorkerFailed };

  explicit Impl(WorkerPoolOptions opts)
      : options(std::move(opts)),
        queue(options.workers, static_cast<std::size_t>(options.queue_capacity), JobQueue::kDefaultRememberedKeys,
              options.affinity_wait) {}
  ~Impl() {
    for (auto& slot : slots) {
      if (slot->wake_fd >= 0) ::close(slot->wake_fd);
    }
  }

  const WorkerPoolOptions options;

  mutable std::mutex mu;
  std::condition_variable sweeper_cv;
  std::condition_variable started_cv;
  JobQueue queue;  // the waiting jobs, what each worker runs, the policies
  std::vector<std::unique_ptr<Slot>> slots;
  bool accepting = true;
  bool stopping = false;
  Clock::time_point stop_deadline = kNoDeadline;
  int first_spawns_reported = 0;
  Status first_spawn_error;
  PoolStats counters;  // the *_total fields and last_worker_event
  std::thread sweeper;

  std::mutex shutdown_mu;  // serializes Shutdown callers
  bool shut_down = false;  // guarded by shutdown_mu

  // ---- helpers; "Locked" ones need mu held --------------------------------

  static void Wake(const Slot& slot) {
    const std::uint64_t one = 1;
    // Fails only if the counter would overflow, and then it is already set.
    [[maybe_unused]] const ssize_t ignored = ::write(slot.wake_fd, &one, sizeof one);
  }

  static void DrainWake(const Slot& slot) {
    std::uint64_t count = 0;
    [[maybe_unused]] const ssize_t ignored = ::read(slot.wake_fd, &count, sizeof count);
  }

  void WakeIdleSlotsLocked(const Slot* except) const {
    for (const auto& slot : slots) {
      if (slot.get() != except && slot->idle) Wake(*slot);
    }
  }

  bool IsStopping() const {
    std::lock_guard lock(mu);
    return stopping;
  }

  std::chrono::milliseconds Backoff(int consecutive_failures) const {
    const auto cap = std::max(kMaxRestartBackoff, options.restart_backoff);
    auto delay = options.restart_backoff;
    for (int i = 1; i < consecutive_failures && delay < cap; ++i) delay *= 2;
    return std::min(delay, cap);
  }

  void RecordEvent(const std::string& line) {
    {
      std::lock_guard lock(mu);
      counters.last_worker_event = line;
    }
    if (options.log_event) {
      try {
        options.log_event(line);
      } catch (...) {
        // A logging failure must not take a supervisor thread down.
      }
    }
  }

  static void ResolveUnstarted(Job& job, Status status) {
    JobOutcome outcome;
    outcome.status = std::move(status);
    outcome.queue_ms = MillisecondsBetween(job.submitted, Clock::now());
    job.promise.set_value(std::move(outcome));
  }

  // The first job that may run on `slot` now (JobQueue's policies), recorded
  // as running there; null if none.
  JobPtr TakeEligibleJobLocked(Slot& slot, Clock::time_point* recheck = nullptr) {
    JobPtr taken = queue.TakeFor(slot.index, Clock::now(), recheck);
    if (!taken) return nullptr;
    slot.cancel_requested = false;
    // A job passed over for preferring this slot must now go elsewhere.
    if (queue.size() > 0) WakeIdleSlotsLocked(&slot);
    return taken;
  }

  // The dispatcher is done with its job (answered or failed): its key and
  // slot are free and `counter` (if any) is bumped. Called before the outcome
  // is resolved, so a caller who sees the outcome also sees it in Stats() and
  // finds the key free for its next job.
  void FinishJob(Slot& slot, bool worker_alive, std::uint64_t PoolStats::*counter = nullptr) {
    std::lock_guard lock(mu);
    if (counter != nullptr) ++(counters.*counter);
    queue.Finish(slot.index, worker_alive);
    slot.cancel_requested = false;
    WakeIdleSlotsLocked(&slot);
  }

  // Puts a job that never reached its (dead) worker back at its place.
  void RequeueLocked(Slot& slot, JobPtr job) {
    queue.Requeue(slot.index, std::move(job));
    slot.cancel_requested = false;
    WakeIdleSlotsLocked(&slot);
  }

  // Sleeps until `until` unless shutdown begins; false if it did.
  bool SleepUnlessStopping(const Slot& slot, Clock::time_point until) {
    while (true) {
      if (IsStopping()) return false;
      if (Clock::now() >= until) return true;
      pollfd wake{slot.wake_fd, POLLIN, 0};
      if (PollUntil(&wake, 1, until) > 0) DrainWake(slot);
    }
  }

  // Spawns a worker and waits for its hello, so that a broken command is
  // found here rather than by the first job.
  StatusOr<WorkerProcess> SpawnReadyWorker(const Slot& slot) {
    StatusOr<WorkerProcess> spawned = WorkerProcess::Spawn(options.worker_argv, options.worker_memory_bytes);
    if (!spawned.ok()) return spawned.status();
    WorkerProcess worker = std::move(*spawned);
    const std::string& program = options.worker_argv[0];
    const auto ready_by = SaturatingAdd(Clock::now(), options.start_timeout);
    while (true) {
      pollfd fds[2] = {{worker.fd(), POLLIN, 0}, {slot.wake_fd, POLLIN, 0}};
      const int ready = PollUntil(fds, 2, ready_by);
      if (ready < 0) {
        const int err = errno;
        worker.Terminate(std::chrono::milliseconds(0));
        return Status(StatusCode::kInternal, "poll failed waiting for worker " + program + ": " + ErrnoText(err));
      }
      if (ready == 0) {
        const WorkerExit exit = worker.Terminate(std::chrono::milliseconds(0));
        return Status(StatusCode::kUnavailable, "worker " + program + " did not become ready within " +
                                                    std::to_string(options.start_timeout.count()) + " ms; it " +
                                                    exit.Describe());
      }
      if (fds[1].revents != 0) {
        DrainWake(slot);
        if (IsStopping()) {
          worker.Terminate(std::chrono::milliseconds(0));
          return Status(StatusCode::kUnavailable, "the worker pool is shutting down");
        }
        if (fds[0].revents == 0) continue;
      }
      StatusOr<Frame> hello = ReadFrame(worker.fd(), ready_by);
      if (hello.ok() && hello->kind == FrameKind::kHello) return worker;
      const std::string why = hello.ok() ? "its first frame was not a hello" : hello.status().message();
      const WorkerExit exit = worker.Terminate(kCrashReapWait);
      return Status(StatusCode::kUnavailable, "worker " + program + " did not become ready (" + why + "); it " +
                                                  exit.Describe() + "; is it a pool worker (RunWorkerLoop on fd 3)?");
    }
  }

  void ReportFirstSpawn(Status status) {
    std::lock_guard lock(mu);
    if (!status.ok() && first_spawn_error.ok()) first_spawn_error = std::move(status);
    ++first_spawns_reported;
    started_cv.notify_all();
  }

  // ---- the dispatcher ----------------------------------------------------

  WaitResult WaitForJob(Slot& slot, const WorkerProcess& worker, JobPtr* job) {
    while (true) {
      // When a job waiting for its busy worker may come here instead.
      Clock::time_point recheck = kNoDeadline;
      {
        std::lock_guard lock(mu);
        if (stopping) {
          slot.idle = false;
          return WaitResult::kStop;
        }
        *job = TakeEligibleJobLocked(slot, &recheck);
        if (*job) {
          slot.idle = false;
          return WaitResult::kJob;
        }
        slot.idle = true;  // set in the same critical section as the scan: no lost wake-up
      }
      pollfd fds[2] = {{slot.wake_fd, POLLIN, 0}, {worker.fd(), POLLIN, 0}};
      const int ready = PollUntil(fds, 2, recheck);
      if (ready > 0 && fds[0].revents != 0) DrainWake(slot);
      // An idle worker has nothing to say: readable means it died (end of
      // stream) or broke the protocol; either way it is replaced.
      if (ready < 0 || fds[1].revents != 0) {
        std::lock_guard lock(mu);
        slot.idle = false;
        return WaitResult::kWorkerGone;
      }
    }
  }

  RunResult RunJob(Slot& slot, WorkerProcess& worker, JobPtr job) {
    const Clock::time_point started = Clock::now();
    const std::string worker_name = "worker " + std::to_string(slot.index);
    const std::string job_name = "job " + std::to_string(job->id);
    bool resolved = false;
    auto resolve = [&](Status status, std::string payload) {
      if (resolved) return;
      resolved = true;
      JobOutcome outcome;
      outcome.status = std::move(status);
      outcome.payload = std::move(payload);
      outcome.queue_ms = MillisecondsBetween(job->submitted, started);
      outcome.run_ms = MillisecondsBetween(started, Clock::now());
      outcome.worker = slot.index;
      job->promise.set_value(std::move(outcome));
    };

    const Clock::time_point deadline = job->spec.deadline;
    if (deadline <= started) {
      FinishJob(slot, true, &PoolStats::expired_in_queue_total);
      resolve(Status(StatusCode::kDeadlineExceeded, "deadline passed before " + job_name + " started (after " +
                                                        Ms(MillisecondsBetween(job->submitted, started)) +
                                                        " in the queue)"),
              "");
      return RunResult::kWorkerHealthy;
    }
    const Clock::time_point kill_at = SaturatingAdd(deadline, options.kill_grace);

    Frame frame;
    frame.kind = FrameKind::kJob;
    frame.job_id = job->id;
    frame.deadline_ns = ToMonotonicNs(deadline);
    frame.payload = std::move(job->spec.payload);
    if (Status sent = WriteFrame(worker.fd(), frame, kill_at); !sent.ok()) {
      const WorkerExit exit = worker.Terminate(kCrashReapWait);
      std::string what = worker_name + " " + exit.Describe() + " before it received " + job_name + " (" +
                         sent.message() + ")";
      bool requeued = false;
      {
        std::lock_guard lock(mu);
        ++counters.crashes_total;
        // The worker died before it could have read the job, so the job did
        // not cause it: give it one more chance, at its place in the queue.
        if (sent.code() == StatusCode::kUnavailable && job->requeues == 0 && !slot.cancel_requested && !stopping) {
          ++job->requeues;
          job->spec.payload = std::move(frame.payload);
          RequeueLocked(slot, std::move(job));
          requeued = true;
        }
      }
      if (requeued) {
        RecordEvent(what + "; the job is queued again");
        return RunResult::kWorkerFailed;
      }
      FinishJob(slot, false);
      RecordEvent(what);
      resolve(Status(StatusCode::kUnavailable, what), "");
      return RunResult::kWorkerFailed;
    }

    while (true) {
      bool cancel = false;
      bool stop = false;
      Clock::time_point stop_at = kNoDeadline;
      {
        std::lock_guard lock(mu);
        cancel = slot.cancel_requested;
        stop = stopping;
        stop_at = stop_deadline;
      }
      const Clock::time_point now = Clock::now();
      if (cancel) {
        worker.Terminate(std::chrono::milliseconds(0));
        FinishJob(slot, false, &PoolStats::cancel_kills_total);
        resolve(Status(StatusCode::kCancelled, job_name + " was cancelled while running on " + worker_name), "");
        RecordEvent(worker_name + " was killed to cancel " + job_name);
        return RunResult::kWorkerKilled;
      }
      if (now >= deadline) {
        resolve(Status(StatusCode::kDeadlineExceeded,
                       "deadline exceeded: " + job_name + " ran " + Ms(MillisecondsBetween(started, now)) + " on " +
                           worker_name + " after " + Ms(MillisecondsBetween(job->submitted, started)) +
                           " in the queue"),
                "");
      }
      if (now >= kill_at) {
        worker.Terminate(std::chrono::milliseconds(0));
        FinishJob(slot, false, &PoolStats::deadline_kills_total);
        RecordEvent(worker_name + " was killed: " + job_name + " did not stop within " +
                    std::to_string(options.kill_grace.count()) + " ms of its deadline");
        return RunResult::kWorkerKilled;
      }
      if (stop && now >= stop_at) {
        worker.Terminate(std::chrono::milliseconds(0));
        FinishJob(slot, false);
        resolve(Status(StatusCode::kUnavailable,
                       "the worker pool shut down while " + job_name + " was running on " + worker_name),
                "");
        return RunResult::kWorkerKilled;
      }

      Clock::time_point wake_at = resolved ? kill_at : deadline;
      if (stop) wake_at = std::min(wake_at, stop_at);
      pollfd fds[2] = {{worker.fd(), POLLIN, 0}, {slot.wake_fd, POLLIN, 0}};
      const int ready = PollUntil(fds, 2, wake_at);
      if (ready < 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // ENOMEM: do not spin
        continue;
      }
      if (ready == 0) continue;
      if (fds[1].revents != 0) DrainWake(slot);
      if (fds[0].revents == 0) continue;

      StatusOr<Frame> reply = ReadFrame(worker.fd(), std::min(kill_at, SaturatingAdd(Clock::now(), kReplyReadTimeout)));
      // The kill time came while the late reply was still arriving: the job
      // overran its grace like one that never answered, and the loop's top
      // kills the worker for it (not a broken worker).
      if (!reply.ok() && reply.status().code() == StatusCode::kDeadlineExceeded && Clock::now() >= kill_at) continue;
      Status broken;
      if (!reply.ok()) {
        broken = reply.status();
      } else if (reply->kind != FrameKind::kReply || reply->job_id != job->id) {
        broken = Status(StatusCode::kInternal, "unexpected frame of kind " +
                                                   std::to_string(static_cast<int>(reply->kind)) + " for job " +
                                                   std::to_string(reply->job_id));
      }
      if (!broken.ok()) {
        const WorkerExit exit = worker.Terminate(kCrashReapWait);
        const std::string what =
            broken.code() == StatusCode::kUnavailable
                ? worker_name + " " + exit.Describe() + " while running " + job_name
                : worker_name + " sent a bad reply to " + job_name + " (" + broken.message() + ") and " +
                      exit.Describe();
        FinishJob(slot, false, &PoolStats::crashes_total);
        RecordEvent(what);
        resolve(Status(StatusCode::kUnavailable, what), "");
        return RunResult::kWorkerFailed;
      }
      FinishJob(slot, true, &PoolStats::jobs_completed_total);
      resolve(std::move(reply->status), std::move(reply->payload));  // no-op if the deadline answered
      return RunResult::kWorkerHealthy;
    }
  }

  void RunDispatcher(Slot& slot) {
    const std::string worker_name = "worker " + std::to_string(slot.index);
    WorkerProcess worker;
    int consecutive_failures = 0;
    bool first_spawn = true;
    Clock::time_point respawn_at = Clock::now();
    while (true) {
      if (!worker.running()) {
        if (!first_spawn && !SleepUnlessStopping(slot, respawn_at)) break;
        StatusOr<WorkerProcess> spawned = SpawnReadyWorker(slot);
        const bool restart = !first_spawn;
        if (first_spawn && !spawned.ok()) {
          ReportFirstSpawn(spawned.status());
          break;  // Start fails and shuts the pool down
        }
        if (!spawned.ok()) {
          if (IsStopping()) break;
          ++consecutive_failures;
          const auto delay = Backoff(consecutive_failures);
          {
            std::lock_guard lock(mu);
            ++counters.spawn_failures_total;
          }
          RecordEvent(worker_name + " could not be restarted: " + spawned.status().message() + "; retrying in " +
                      std::to_string(delay.count()) + " ms");
          respawn_at = Clock::now() + delay;
          continue;
        }
        worker = std::move(*spawned);
        {
          std::lock_guard lock(mu);
          queue.SetAlive(slot.index, true);
          if (restart) ++counters.restarts_total;
          WakeIdleSlotsLocked(&slot);
        }
        if (first_spawn) {
          first_spawn = false;
          ReportFirstSpawn(Status());  // after `alive`, so Start returns a Healthy() pool
        }
      }

      JobPtr job;
      const WaitResult waited = WaitForJob(slot, worker, &job);
      if (waited == WaitResult::kStop) break;
      if (waited == WaitResult::kWorkerGone) {
        const WorkerExit exit = worker.Terminate(kCrashReapWait);
        ++consecutive_failures;
        const auto delay = Backoff(consecutive_failures);
        {
          std::lock_guard lock(mu);
          queue.SetAlive(slot.index, false);
          ++counters.crashes_total;
          WakeIdleSlotsLocked(&slot);
        }
        RecordEvent(worker_name + " " + exit.Describe() + " while idle; restarting in " +
                    std::to_string(delay.count()) + " ms");
        respawn_at = Clock::now() + delay;
        continue;
      }

      switch (RunJob(slot, worker, std::move(job))) {
        case RunResult::kWorkerHealthy:
          consecutive_failures = 0;
          break;
        case RunResult::kWorkerKilled:  // the pool's decision, not a fault: restart at once
          respawn_at = Clock::now();
          break;
        case RunResult::kWorkerFailed:
          ++consecutive_failures;
          respawn_at = Clock::now() + Backoff(consecutive_failures);
          break;
      }
    }
    // End of stream lets an idle worker exit 0 by itself.
    if (worker.running()) worker.Terminate(options.kill_grace);
    std::lock_guard lock(mu);
    queue.SetAlive(slot.index, false);
  }

  // Fails queued jobs whose deadline passes while no dispatcher looks.
  void RunSweeper() {
    std::unique_lock lock(mu);
    while (!stopping) {
      const Clock::time_point now = Clock::now();
      Clock::time_point earliest = kNoDeadline;
      std::vector<JobPtr> expired = queue.TakeExpired(now, &earliest);
      if (!expired.empty()) {
        counters.expired_in_queue_total += expired.size();
        WakeIdleSlotsLocked(nullptr);  // a key's next job may now be eligible
        lock.unlock();
        for (JobPtr& job : expired) {
          ResolveUnstarted(*job, Status(StatusCode::kDeadlineExceeded,
                                        "deadline passed after " + Ms(MillisecondsBetween(job->submitted, now)) +
                                            " in the queue; job " + std::to_string(job->id) + " never started"));
        }
        lock.lock();
        continue;
      }
      if (earliest == kNoDeadline) {
        sweeper_cv.wait(lock);
      } else {
        sweeper_cv.wait_until(lock, earliest);
      }
    }
  }
};

WorkerPool::WorkerPool(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WorkerPool::~WorkerPool() { Shutdown(std::chrono::milliseconds(0)); }

StatusOr<std::unique_ptr<WorkerPool>> WorkerPool::Start(WorkerPoolOptions options) {
  if (Status valid = options.Validate(); !valid.ok()) return valid;
  auto impl = std::make_unique<Impl>(std::move(options));
  for (int i = 0; i < impl->options.workers; ++i) {
    auto slot = std::make_unique<Impl::Slot>();
    slot->index = i;
    slot->wake_fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (slot->wake_fd < 0) return Status(StatusCode::kInternal, "eventfd failed: " + ErrnoText(errno));
    impl->slots.push_back(std::move(slot));
  }
  std::unique_ptr<WorkerPool> pool(new WorkerPool(std::move(impl)));
  Impl& state = *pool->impl_;
  int threads_started = 0;
  try {
    state.sweeper = std::thread([&state] { state.RunSweeper(); });
    for (auto& slot : state.slots) {
      Impl::Slot* raw = slot.get();
      slot->thread = std::thread([&state, raw] { state.RunDispatcher(*raw); });
      ++threads_started;
    }
  } catch (const std::exception& error) {
    {
      std::lock_guard lock(state.mu);
      state.first_spawns_reported += state.options.workers - threads_started;
      if (state.first_spawn_error.ok()) {
        state.first_spawn_error = Status(StatusCode::kInternal, std::string("cannot start a pool thread: ") + error.what());
      }
    }
  }
  Status failure;
  {
    std::unique_lock lock(state.mu);
    state.started_cv.wait(lock, [&] { return state.first_spawns_reported >= state.options.workers; });
    failure = state.first_spawn_error;
  }
  if (!failure.ok()) {
    pool->Shutdown(std::chrono::milliseconds(0));
    return failure;
  }
  return pool;
}

JobTicket WorkerPool::Submit(JobSpec spec) {
  if (spec.payload.size() > kMaxFrameBytes - kFrameHeaderBytes) {
    return ReadyTicket(Status(StatusCode::kResourceExhausted,
                              "payload of " + std::to_string(spec.payload.size()) +
                                  " bytes exceeds the worker frame limit of " +
                                  std::to_string(kMaxFrameBytes - kFrameHeaderBytes)));
  }
  const Clock::time_point now = Clock::now();
  if (spec.deadline <= now) {
    return ReadyTicket(Status(StatusCode::kDeadlineExceeded, "the job's deadline had passed when it was submitted"));
  }
  auto job = std::make_unique<Impl::Job>();
  job->spec = std::move(spec);
  job->submitted = now;
  std::future<JobOutcome> outcome = job->promise.get_future();
  Impl& state = *impl_;
  std::uint64_t id = 0;
  {
    std::lock_guard lock(state.mu);
    if (!state.accepting) return ReadyTicket(Status(StatusCode::kUnavailable, "the worker pool is shutting down"));
    StatusOr<std::uint64_t> queued = state.queue.Push(std::move(job));
    if (!queued.ok()) {
      ++state.counters.rejected_queue_full_total;
      return ReadyTicket(queued.status());
    }
    id = *queued;
    state.WakeIdleSlotsLocked(nullptr);
  }
  state.sweeper_cv.notify_one();
  return JobTicket{id, std::move(outcome)};
}

bool WorkerPool::Cancel(std::uint64_t job_id) {
  Impl& state = *impl_;
  Impl::JobPtr withdrawn;
  {
    std::lock_guard lock(state.mu);
    withdrawn = state.queue.Remove(job_id);
    if (withdrawn) {
      state.WakeIdleSlotsLocked(nullptr);  // the key's next job may now be eligible
    } else {
      const int worker = state.queue.WorkerRunning(job_id);
      if (worker < 0) return false;
      Impl::Slot& slot = *state.slots[static_cast<std::size_t>(worker)];
      slot.cancel_requested = true;
      Impl::Wake(slot);
      return true;
    }
  }
  Impl::ResolveUnstarted(*withdrawn, Status(StatusCode::kCancelled,
                                            "job " + std::to_string(job_id) + " was cancelled while queued"));
  return true;
}

PoolStats WorkerPool::Stats() const {
  const Impl& state = *impl_;
  std::lock_guard lock(state.mu);
  PoolStats stats = state.counters;
  stats.workers_configured = state.options.workers;
  for (int worker = 0; worker < state.options.workers; ++worker) {
    if (state.queue.Alive(worker)) ++stats.workers_alive;
    if (state.queue.Running(worker) != nullptr) ++stats.jobs_running;
  }
  stats.queued_interactive = static_cast<int>(state.queue.Waiting(JobPriority::kInteractive));
  stats.queued_batch = static_cast<int>(state.queue.Waiting(JobPriority::kBatch));
  return stats;
}

bool WorkerPool::Healthy() const {
  const Impl& state = *impl_;
  std::lock_guard lock(state.mu);
  if (!state.accepting) return false;
  for (int worker = 0; worker < state.options.workers; ++worker) {
    if (state.queue.Alive(worker)) return true;
  }
  return false;
}

void WorkerPool::Shutdown(std::chrono::milliseconds grace) {
  Impl& state = *impl_;
  std::lock_guard shutdown_lock(state.shutdown_mu);
  if (state.shut_down) return;
  std::vector<Impl::JobPtr> drained;
  {
    std::lock_guard lock(state.mu);
    state.accepting = false;
    state.stopping = true;
    state.stop_deadline = SaturatingAdd(Clock::now(), std::max(grace, std::chrono::milliseconds(0)));
    drained = state.queue.Drain();
    for (const auto& slot : state.slots) Impl::Wake(*slot);
  }
  state.sweeper_cv.notify_all();
  for (Impl::JobPtr& job : drained) {
    Impl::ResolveUnstarted(*job, Status(StatusCode::kUnavailable, "the worker pool shut down before job " +
                                                                      std::to_string(job->id) + " started"));
  }
  for (const auto& slot : state.slots) {
    if (slot->thread.joinable()) slot->thread.join();
  }
  if (state.sweeper.joinable()) state.sweeper.join();
  state.shut_down = true;
}

}  // namespace drc::pool
