#include "server/pool/job_queue.h"

#include <algorithm>
#include <utility>

namespace drc::pool {

JobQueue::JobQueue(int workers, std::size_t capacity, std::size_t remembered_keys,
                   std::chrono::milliseconds affinity_wait)
    : capacity_(capacity),
      remembered_keys_(remembered_keys),
      affinity_wait_(std::max(affinity_wait, std::chrono::milliseconds(0))),
      workers_(static_cast<std::size_t>(std::max(workers, 0))) {}

StatusOr<std::uint64_t> JobQueue::Push(PendingJobPtr job) {
  if (size() >= capacity_) {
    return Status(StatusCode::kResourceExhausted,
                  "the job queue is full (" + std::to_string(capacity_) + " jobs waiting)");
  }
  const std::uint64_t id = next_id_++;
  job->id = id;
  if (!job->spec.affinity_key.empty()) keys_[job->spec.affinity_key].queued.push_back(id);
  queues_[static_cast<int>(job->spec.priority)].push_back(std::move(job));
  return id;
}

PendingJobPtr JobQueue::TakeFor(int worker, Clock::time_point now, Clock::time_point* recheck) {
  if (recheck != nullptr) *recheck = Clock::time_point::max();
  for (auto& queue : queues_) {
    for (auto it = queue.begin(); it != queue.end(); ++it) {
      PendingJob& job = **it;
      if (!job.spec.affinity_key.empty()) {
        KeyState& key = keys_.at(job.spec.affinity_key);
        if (key.running_on >= 0 || key.queued.front() != job.id) continue;
        if (key.last_worker >= 0 && key.last_worker != worker) {
          const Worker& preferred = workers_[static_cast<std::size_t>(key.last_worker)];
          // The worker holding the key's cache takes the job when it looks
          // next if it is free, and is waited for while busy up to the
          // affinity wait; a dead one is not waited for.
          if (preferred.alive && preferred.running == nullptr) continue;
          const Clock::time_point stealable = job.submitted + affinity_wait_;
          if (preferred.alive && now < stealable) {
            if (recheck != nullptr) *recheck = std::min(*recheck, stealable);
            continue;
          }
        }
        key.queued.pop_front();
        key.running_on = worker;
      }
      PendingJobPtr taken = std::move(*it);
      queue.erase(it);
      Worker& state = workers_[static_cast<std::size_t>(worker)];
      state.running = taken.get();
      state.running_id = taken->id;
      state.running_key = taken->spec.affinity_key;
      return taken;
    }
  }
  return nullptr;
}

void JobQueue::Finish(int worker, bool worker_alive) {
  Worker& state = workers_[static_cast<std::size_t>(worker)];
  if (state.running == nullptr) return;
  if (!state.running_key.empty()) {
    auto it = keys_.find(state.running_key);
    if (it != keys_.end()) {
      it->second.running_on = -1;
      // A replaced process has no cache, so no preference survives it.
      it->second.last_worker = worker_alive ? worker : -1;
      PruneKey(it);
    }
  }
  state.running = nullptr;
  state.running_key.clear();
  if (!worker_alive) state.alive = false;
}

void JobQueue::Requeue(int worker, PendingJobPtr job) {
  if (!job->spec.affinity_key.empty()) {
    KeyState& key = keys_[job->spec.affinity_key];
    key.running_on = -1;
    key.last_worker = -1;
    key.queued.push_front(job->id);  // it was the key's oldest
  }
  auto& queue = queues_[static_cast<int>(job->spec.priority)];
  const std::uint64_t id = job->id;
  auto at = std::find_if(queue.begin(), queue.end(), [id](const PendingJobPtr& other) { return other->id > id; });
  queue.insert(at, std::move(job));
  Worker& state = workers_[static_cast<std::size_t>(worker)];
  state.running = nullptr;
  state.running_key.clear();
  state.alive = false;
}

PendingJobPtr JobQueue::Remove(std::uint64_t id) {
  for (auto& queue : queues_) {
    auto it = std::find_if(queue.begin(), queue.end(), [id](const PendingJobPtr& job) { return job->id == id; });
    if (it != queue.end()) {
      ForgetWaiting(**it);
      PendingJobPtr removed = std::move(*it);
      queue.erase(it);
      return removed;
    }
  }
  return nullptr;
}

std::vector<PendingJobPtr> JobQueue::TakeExpired(Clock::time_point now, Clock::time_point* earliest) {
  Clock::time_point soonest = Clock::time_point::max();
  std::vector<PendingJobPtr> expired;
  for (auto& queue : queues_) {
    for (auto it = queue.begin(); it != queue.end();) {
      if ((*it)->spec.deadline <= now) {
        ForgetWaiting(**it);
        expired.push_back(std::move(*it));
        it = queue.erase(it);
      } else {
        soonest = std::min(soonest, (*it)->spec.deadline);
        ++it;
      }
    }
  }
  if (earliest != nullptr) *earliest = soonest;
  return expired;
}

std::vector<PendingJobPtr> JobQueue::Drain() {
  std::vector<PendingJobPtr> drained;
  for (auto& queue : queues_) {
    for (auto& job : queue) drained.push_back(std::move(job));
    queue.clear();
  }
  for (auto it = keys_.begin(); it != keys_.end();) {
    it->second.queued.clear();
    if (it->second.running_on < 0) {
      it = keys_.erase(it);
    } else {
      ++it;
    }
  }
  return drained;
}

void JobQueue::SetAlive(int worker, bool alive) { workers_[static_cast<std::size_t>(worker)].alive = alive; }

bool JobQueue::Alive(int worker) const { return workers_[static_cast<std::size_t>(worker)].alive; }

const PendingJob* JobQueue::Running(int worker) const { return workers_[static_cast<std::size_t>(worker)].running; }

int JobQueue::WorkerRunning(std::uint64_t id) const {
  for (std::size_t i = 0; i < workers_.size(); ++i) {
    if (workers_[i].running != nullptr && workers_[i].running_id == id) return static_cast<int>(i);
  }
  return -1;
}

// Forgets a key's entry once nothing waits on or runs it, keeping only the
// "last worker" preference, and that only for a bounded number of keys.
void JobQueue::PruneKey(KeyMap::iterator it) {
  const KeyState& state = it->second;
  if (!state.queued.empty() || state.running_on >= 0) return;
  if (state.last_worker < 0 || keys_.size() > remembered_keys_) keys_.erase(it);
}

// A waiting job leaves its key's order (cancelled, expired); the key's next
// job may now be eligible.
void JobQueue::ForgetWaiting(const PendingJob& job) {
  if (job.spec.affinity_key.empty()) return;
  auto it = keys_.find(job.spec.affinity_key);
  if (it == keys_.end()) return;
  auto& queued = it->second.queued;
  queued.erase(std::remove(queued.begin(), queued.end(), job.id), queued.end());
  PruneKey(it);
}

}  // namespace drc::pool
