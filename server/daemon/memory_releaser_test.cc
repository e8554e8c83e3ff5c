#include "server/daemon/memory_releaser.h"

#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/sanitizers.h"

namespace drc::daemon {
namespace {

// VmRSS of this process in KiB, from /proc/self/status.
long ResidentKib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

TEST(MemoryReleaser, FreedSmallBlocksGoBackToTheKernel) {
  if (kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's allocator replaces the malloc that malloc_trim trims";
  // 128 MiB in 1 KiB blocks (below the mmap threshold: heap memory), all
  // freed but the last, which pins the heap's top so free() cannot trim it.
  constexpr int kBlocks = 128 * 1024;
  std::vector<std::unique_ptr<char[]>> blocks;
  blocks.reserve(kBlocks);
  for (int i = 0; i < kBlocks; ++i) {
    blocks.push_back(std::make_unique<char[]>(1024));
    std::memset(blocks.back().get(), 1, 1024);  // resident, not just reserved
  }
  std::unique_ptr<char[]> top = std::move(blocks.back());
  blocks.pop_back();
  blocks.clear();
  blocks.shrink_to_fit();
  const long before = ResidentKib();
  EXPECT_FALSE(ReleaseFreeHeap(std::size_t{1} << 40)) << "under the threshold: nothing to do";
  ASSERT_TRUE(ReleaseFreeHeap(std::size_t{64} << 20));
  const long after = ResidentKib();
  EXPECT_LT(after, before - 64 * 1024) << "before " << before << " KiB, after " << after << " KiB";
  EXPECT_EQ(top[1023], 1) << "the live block is untouched";
}

TEST(MemoryReleaser, ARequestThreadsLargeBodiesGoBackWhenFreedOnceTheThresholdsAreBound) {
  if (kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's allocator replaces glibc's malloc and its thresholds";
  ASSERT_TRUE(BoundHeapRetention(std::size_t{1} << 20));
  long held = 0, after = 0;
  // Two 16 MiB bodies, one after the other, on a thread of its own (its own
  // arena). Unbound, freeing the first raises the mmap threshold past 16 MiB,
  // so the second comes from the arena, whose top then stays resident: the
  // drcd behaviour behind the hostile suite's final-RSS check.
  std::thread request([&] {
    for (int body = 0; body < 2; ++body) {
      std::vector<char> large(std::size_t{16} << 20, 1);
      held = ResidentKib();
    }
    after = ResidentKib();
  });
  request.join();
  EXPECT_LT(after, held - 12 * 1024) << "with the body " << held << " KiB, after it " << after << " KiB";
}

TEST(MemoryReleaser, StopsPromptly) {
  const auto start = std::chrono::steady_clock::now();
  { MemoryReleaser releaser(std::chrono::hours(1), 0); }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

}  // namespace
}  // namespace drc::daemon
