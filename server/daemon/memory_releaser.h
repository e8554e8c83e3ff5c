#pragma once

// Gives freed heap memory back to the kernel. glibc keeps what a request's
// JSON document freed in its arenas (one per request thread), so after a
// burst of large bodies drcd would hold its peak for good; a background
// thread trims the arenas when they hold much free memory.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>

namespace drc::daemon {

/// When the malloc arenas hold more than `threshold_bytes` free, returns
/// the free pages to the kernel (malloc_trim) and true; else false. Costs a
/// walk of the arenas. Thread-safe.
bool ReleaseFreeHeap(std::size_t threshold_bytes);

/// Calls ReleaseFreeHeap every `period` on its own thread until destroyed.
class MemoryReleaser {
 public:
  /// Starts the thread.
  MemoryReleaser(std::chrono::milliseconds period, std::size_t threshold_bytes);
  /// Stops and joins the thread (within one trim).
  ~MemoryReleaser();
  MemoryReleaser(const MemoryReleaser&) = delete;
  MemoryReleaser& operator=(const MemoryReleaser&) = delete;

 private:
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace drc::daemon
