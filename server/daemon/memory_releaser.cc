#include "server/daemon/memory_releaser.h"

#include <malloc.h>

namespace drc::daemon {

bool ReleaseFreeHeap(std::size_t threshold_bytes) {
  const struct mallinfo2 heap = ::mallinfo2();
  if (heap.fordblks <= threshold_bytes) return false;
  ::malloc_trim(0);
  return true;
}

bool BoundHeapRetention(std::size_t threshold_bytes) {
  const int bytes = static_cast<int>(threshold_bytes);
  const bool trim = ::mallopt(M_TRIM_THRESHOLD, bytes) == 1;
  const bool mmap = ::mallopt(M_MMAP_THRESHOLD, bytes) == 1;
  return trim && mmap;
}

MemoryReleaser::MemoryReleaser(std::chrono::milliseconds period, std::size_t threshold_bytes) {
  thread_ = std::thread([this, period, threshold_bytes] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period, [this] { return stopping_; })) {
      lock.unlock();
      ReleaseFreeHeap(threshold_bytes);
      lock.lock();
    }
  });
}

MemoryReleaser::~MemoryReleaser() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

}  // namespace drc::daemon
