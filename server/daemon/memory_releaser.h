#pragma once

// Gives freed heap memory back to the kernel. glibc keeps what a request's
// JSON document freed in its arenas (one per request thread), so after a
// burst of large bodies drcd would hold its peak for good; a background
// thread trims the arenas when they hold much free memory. Trimming is not
// enough alone: malloc_trim never shrinks a thread arena's top (only free()
// does, past the trim threshold), and glibc raises its mmap and trim
// thresholds after every large block freed (up to 32 and 64 MiB), so later
// large bodies come from the arenas and their tops stay resident. drcd
// fixes both thresholds (BoundHeapRetention): a large body is a mapping of
// its own, unmapped when freed.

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

/// Fixes glibc's trim and mmap thresholds (M_TRIM_THRESHOLD, M_MMAP_THRESHOLD)
/// at `threshold_bytes`, which also stops their dynamic growth: a block of
/// that size or more is its own mapping, unmapped when freed, and an arena
/// whose free top reaches it gives it back in free(). Process-wide; call
/// before request threads start. Returns false if glibc refused a value.
bool BoundHeapRetention(std::size_t threshold_bytes);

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
