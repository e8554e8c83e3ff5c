#include "server/daemon/memory_releaser.h"

#include <malloc.h>

namespace drc::daemon {

bool ReleaseFreeHeap(std::size_t threshold_bytes) {
  const struct mallinfo2 heap = ::mallinfo2();
  if (heap.fordblks <= threshold_bytes) return false;
  ::malloc_trim(0);
  return true;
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
