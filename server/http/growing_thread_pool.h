#pragma once

// The HTTP server's connection threads. httplib's ThreadPool has a fixed
// number of threads and queues every further connection behind them, so a
// few slow clients made every other request wait. This pool starts a thread
// whenever no idle one is left (up to a bound), so that a connection never
// waits behind another, and lets threads beyond the resident ones end after
// being idle for a while, which gives their memory back.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace drc::http {

/// Sizes of a GrowingThreadPool.
struct GrowingThreadPoolOptions {
  /// Threads kept even when idle (at least 1).
  size_t resident_threads = 8;
  /// Threads at most (at least resident_threads); tasks beyond wait in FIFO
  /// order for a thread.
  size_t max_threads = 256;
  /// An idle thread beyond the resident ones ends after this long.
  std::chrono::milliseconds idle_retirement{5000};
};

/// A thread pool that grows on demand. Thread-safe.
class GrowingThreadPool {
 public:
  /// Starts the resident threads.
  explicit GrowingThreadPool(GrowingThreadPoolOptions options);
  /// Shutdown().
  ~GrowingThreadPool();

  GrowingThreadPool(const GrowingThreadPool&) = delete;
  GrowingThreadPool& operator=(const GrowingThreadPool&) = delete;

  /// Runs `task` on an idle thread, on a new one when none is idle and
  /// fewer than max_threads run, else as soon as a thread is free. An
  /// exception thrown by the task is swallowed (none crosses a thread).
  /// After Shutdown the task is dropped.
  void Submit(std::function<void()> task);

  /// Runs the tasks already submitted to completion, then joins every
  /// thread. Idempotent.
  void Shutdown();

  /// Threads alive now (idle or busy).
  size_t thread_count() const;

 private:
  void StartThreadLocked();
  void JoinRetiredLocked(std::vector<std::thread>& out);
  void Work(size_t id);

  const GrowingThreadPoolOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable work_available_;
  std::deque<std::function<void()>> tasks_;
  std::map<size_t, std::thread> threads_;
  std::vector<size_t> retired_;
  size_t next_id_ = 0;
  size_t idle_ = 0;
  bool shutting_down_ = false;
};

}  // namespace drc::http
