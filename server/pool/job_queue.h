#pragma once

// The worker pool's waiting room and its scheduling policies, with no
// processes, pipes, threads or locks: WorkerPool holds its own mutex around
// every call and does the waking, killing and answering; this class only
// decides which job goes where, so that each policy can be tested directly.
//
// Policies (the ones worker_pool.h promises its callers):
// - Order: interactive jobs before batch jobs; first in, first out within a
//   priority.
// - Affinity: jobs with the same non-empty key run one at a time in
//   submission order (across priorities: a batch job blocks a later
//   interactive job of the same key), on the worker that ran the key last
//   while that worker is alive: a job waits for it while it is busy, up to
//   `affinity_wait` after the job's submission, and then runs on any free
//   worker. Why wait: moving a key costs the other worker a cache miss (a
//   controller's state, spec and scenarios sent and restored, or the
//   controller rebuilt), more than a short job takes; without the limit a
//   long job would leave the other worker idle. A worker that died (or was
//   killed) keeps no preference: its replacement has no cache.
// - Limit: at most `capacity` jobs wait; running jobs do not count.
// - Deadline: TakeExpired removes the waiting jobs whose deadline passed.
//
// Workers are numbered 0 .. workers-1. A worker is "alive" once the pool says
// so (SetAlive) and "free" while it runs no job of this queue.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/status.h"
#include "server/pool/worker_pool.h"

namespace drc::pool {

using Clock = std::chrono::steady_clock;

/// One submitted job while the pool holds it: waiting here, or running on a
/// worker (then owned by that worker's dispatcher). Plain value type.
struct PendingJob {
  /// Assigned by JobQueue::Push: 1, 2, 3, ... in submission order.
  std::uint64_t id = 0;
  JobSpec spec;
  /// When Submit accepted it (for queue_ms).
  Clock::time_point submitted;
  /// How often it went back to the queue because its worker died before it
  /// could have read it (the pool allows once).
  int requeues = 0;
  /// Set exactly once by whoever ends the job.
  std::promise<JobOutcome> promise;
};

/// Owning pointer to a PendingJob.
using PendingJobPtr = std::unique_ptr<PendingJob>;

/// The queue. Not thread-safe: the caller serializes every call.
class JobQueue {
 public:
  /// Affinity keys remembered only for their "last worker" preference are
  /// forgotten beyond this many, so memory cannot grow with every key ever
  /// seen (keys that wait or run are always kept).
  static constexpr std::size_t kDefaultRememberedKeys = 4096;

  /// How long a job waits for its key's busy worker by default.
  static constexpr std::chrono::milliseconds kDefaultAffinityWait{5};

  /// `workers` >= 1 workers, all initially not alive; at most `capacity`
  /// >= 1 waiting jobs; at most `remembered_keys` idle keys keep a
  /// preference; a job waits up to `affinity_wait` (>= 0) for its key's busy
  /// worker.
  JobQueue(int workers, std::size_t capacity, std::size_t remembered_keys = kDefaultRememberedKeys,
           std::chrono::milliseconds affinity_wait = kDefaultAffinityWait);

  /// Appends `job` at the end of its priority and gives it the next id,
  /// which it returns. kResourceExhausted ("the job queue is full (N jobs
  /// waiting)") when `capacity` jobs wait; the job is then dropped.
  StatusOr<std::uint64_t> Push(PendingJobPtr job);

  /// The first job, in priority-then-submission order, that may run on
  /// `worker` now under the affinity policy, removed from the queue and
  /// recorded as running there; null when none may (the worker stays free).
  /// `worker` must be free. A job passed over here because it prefers
  /// another free worker is taken by that worker's next call; one passed
  /// over because it waits for its busy worker may be taken here from
  /// `*recheck` on (if not null: the earliest such time, or
  /// Clock::time_point::max() when no job waits so), unless that worker
  /// takes it first.
  PendingJobPtr TakeFor(int worker, Clock::time_point now = Clock::now(), Clock::time_point* recheck = nullptr);

  /// The job running on `worker` ended. Its key is free for its next job and
  /// remembers `worker` if `worker_alive`; otherwise the worker is marked not
  /// alive and the key prefers no worker. No-op if `worker` runs nothing.
  void Finish(int worker, bool worker_alive);

  /// Puts the job running on `worker`, which never reached the (dead) worker,
  /// back at its place in submission order and first of its key; the worker
  /// is marked not alive. `job` must be the one TakeFor(worker) returned.
  void Requeue(int worker, PendingJobPtr job);

  /// Removes waiting job `id` (a cancel); null when it is not waiting.
  PendingJobPtr Remove(std::uint64_t id);

  /// Removes every waiting job whose deadline is <= `now`, in queue order.
  /// `*earliest` (if not null) becomes the earliest deadline among the jobs
  /// that stay, or Clock::time_point::max() when none has one.
  std::vector<PendingJobPtr> TakeExpired(Clock::time_point now, Clock::time_point* earliest);

  /// Removes every waiting job (shutdown), interactive ones first, and
  /// forgets every key that no running job holds.
  std::vector<PendingJobPtr> Drain();

  /// Records whether `worker` has a ready process. A worker that is not
  /// alive is never waited for by the affinity policy.
  void SetAlive(int worker, bool alive);

  /// Whether `worker` has a ready process (as last set).
  bool Alive(int worker) const;

  /// The job running on `worker` (owned by its dispatcher), or null.
  const PendingJob* Running(int worker) const;

  /// The worker running job `id`, or -1 when it runs on none.
  int WorkerRunning(std::uint64_t id) const;

  /// Jobs waiting in total.
  std::size_t size() const { return queues_[0].size() + queues_[1].size(); }

  /// Jobs waiting with `priority`.
  std::size_t Waiting(JobPriority priority) const { return queues_[static_cast<int>(priority)].size(); }

  /// Affinity keys the queue currently tracks (waiting, running or
  /// remembered for their preference).
  std::size_t TrackedKeys() const { return keys_.size(); }

 private:
  struct KeyState {
    std::deque<std::uint64_t> queued;  // ids of waiting jobs, submission order
    int running_on = -1;               // worker running one of them, or -1
    int last_worker = -1;              // worker whose live process ran the key last
  };
  // What the queue keeps of a running job is its own copy (id, key): the
  // job itself belongs to its dispatcher, which may end it before Finish.
  struct Worker {
    bool alive = false;
    const PendingJob* running = nullptr;  // returned by Running(), never read here
    std::uint64_t running_id = 0;
    std::string running_key;
  };
  using KeyMap = std::unordered_map<std::string, KeyState>;

  void PruneKey(KeyMap::iterator it);
  void ForgetWaiting(const PendingJob& job);

  std::size_t capacity_;
  std::size_t remembered_keys_;
  Clock::duration affinity_wait_;
  std::deque<PendingJobPtr> queues_[2];  // indexed by JobPriority, each in id order
  KeyMap keys_;
  std::vector<Worker> workers_;
  std::uint64_t next_id_ = 1;
};

}  // namespace drc::pool
