#include "server/http/growing_thread_pool.h"

#include <algorithm>
#include <system_error>
#include <utility>

namespace drc::http {

GrowingThreadPool::GrowingThreadPool(GrowingThreadPoolOptions options)
    : options_{std::max<size_t>(1, options.resident_threads),
               std::max({size_t{1}, options.resident_threads, options.max_threads}), options.idle_retirement} {
  std::lock_guard lock(mutex_);
  for (size_t i = 0; i < options_.resident_threads; ++i) StartThreadLocked();
}

GrowingThreadPool::~GrowingThreadPool() { Shutdown(); }

void GrowingThreadPool::StartThreadLocked() {
  const size_t id = next_id_++;
  try {
    threads_.emplace(id, std::thread([this, id] { Work(id); }));
  } catch (const std::system_error&) {
    // Out of threads: the task waits for a running one.
  }
}

void GrowingThreadPool::JoinRetiredLocked(std::vector<std::thread>& out) {
  for (size_t id : retired_) {
    auto found = threads_.find(id);
    if (found == threads_.end()) continue;
    out.push_back(std::move(found->second));
    threads_.erase(found);
  }
  retired_.clear();
}

void GrowingThreadPool::Submit(std::function<void()> task) {
  std::vector<std::thread> retired;
  {
    std::lock_guard lock(mutex_);
    if (shutting_down_) return;
    JoinRetiredLocked(retired);
    tasks_.push_back(std::move(task));
    // Every idle thread takes one waiting task; start one for the rest.
    if (tasks_.size() > idle_ && threads_.size() - retired_.size() < options_.max_threads) StartThreadLocked();
  }
  work_available_.notify_one();
  // Retired threads have left Work(); joining them is immediate.
  for (std::thread& thread : retired) thread.join();
}

void GrowingThreadPool::Shutdown() {
  std::vector<std::thread> threads;
  {
    std::lock_guard lock(mutex_);
    shutting_down_ = true;
    for (auto& [id, thread] : threads_) threads.push_back(std::move(thread));
    threads_.clear();
    retired_.clear();
  }
  work_available_.notify_all();
  for (std::thread& thread : threads) {
    if (thread.joinable()) thread.join();
  }
}

size_t GrowingThreadPool::thread_count() const {
  std::lock_guard lock(mutex_);
  return threads_.size() - retired_.size();
}

void GrowingThreadPool::Work(size_t id) {
  std::unique_lock lock(mutex_);
  for (;;) {
    ++idle_;
    const bool woken = work_available_.wait_for(lock, options_.idle_retirement,
                                                [this] { return shutting_down_ || !tasks_.empty(); });
    --idle_;
    if (!tasks_.empty()) {
      std::function<void()> task = std::move(tasks_.front());
      tasks_.pop_front();
      lock.unlock();
      try {
        task();
      } catch (...) {
        // A task reports its own failures; this thread keeps serving.
      }
      task = nullptr;
      lock.lock();
      continue;
    }
    if (shutting_down_) return;
    const size_t alive = threads_.size() - retired_.size();
    if (!woken && alive > options_.resident_threads) {
      retired_.push_back(id);
      return;
    }
  }
}

}  // namespace drc::http
