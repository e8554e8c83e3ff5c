#include "server/http/growing_thread_pool.h"

#include <atomic>
#include <chrono>
#include <future>
#include <thread>

#include <gtest/gtest.h>

namespace drc::http {
namespace {

using namespace std::chrono_literals;

// Polls `condition` for up to 5 s.
template <typename Condition>
bool Eventually(Condition condition) {
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(GrowingThreadPoolTest, ATaskNeverWaitsBehindBlockedOnesUpToTheBound) {
  GrowingThreadPool pool({.resident_threads = 2, .max_threads = 6, .idle_retirement = 200ms});
  EXPECT_EQ(pool.thread_count(), 2u);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> blocked{0};
  for (int i = 0; i < 5; ++i) {
    pool.Submit([&] {
      ++blocked;
      released.wait();
    });
  }
  ASSERT_TRUE(Eventually([&] { return blocked == 5; }));
  // A sixth task runs although five block: the pool grew.
  std::promise<void> ran;
  pool.Submit([&] { ran.set_value(); });
  EXPECT_EQ(ran.get_future().wait_for(2s), std::future_status::ready);
  EXPECT_LE(pool.thread_count(), 6u);

  // At the bound a further task waits for a thread instead of growing it.
  for (int i = 0; i < 6; ++i) {
    pool.Submit([&] {
      ++blocked;
      released.wait();
    });
  }
  ASSERT_TRUE(Eventually([&] { return blocked == 6; }));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(blocked, 6);
  EXPECT_EQ(pool.thread_count(), 6u);
  release.set_value();
  ASSERT_TRUE(Eventually([&] { return blocked == 11; }));

  // Idle threads beyond the resident ones end.
  EXPECT_TRUE(Eventually([&] { return pool.thread_count() == 2; }));
}

TEST(GrowingThreadPoolTest, ShutdownRunsQueuedTasksAndSwallowsExceptions) {
  std::atomic<int> done{0};
  {
    GrowingThreadPool pool({.resident_threads = 1, .max_threads = 1, .idle_retirement = 1s});
    pool.Submit([] { throw 1; });
    for (int i = 0; i < 10; ++i) pool.Submit([&] { ++done; });
    pool.Shutdown();
    EXPECT_EQ(done, 10);
    pool.Submit([&] { ++done; });  // dropped after shutdown
    pool.Shutdown();
  }
  EXPECT_EQ(done, 10);
}

}  // namespace
}  // namespace drc::http
