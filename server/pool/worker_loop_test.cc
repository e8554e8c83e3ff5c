#include "server/pool/worker_loop.h"

#include <sys/socket.h>
#include <unistd.h>

#include <future>
#include <stdexcept>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/pool/frame.h"

namespace drc::pool {
namespace {

using ::testing::HasSubstr;

// Runs RunWorkerLoop on a thread over a socketpair, as a worker process
// would on fd 3; the test plays the daemon on the other end.
class LoopHarness {
 public:
  explicit LoopHarness(WorkerHandler handler) {
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds_), 0);
    exit_code_ = std::async(std::launch::async, [this, handler = std::move(handler)] {
      return RunWorkerLoop(fds_[1], handler);
    });
    StatusOr<Frame> hello = ReadFrame(fds_[0]);
    EXPECT_TRUE(hello.ok() && hello->kind == FrameKind::kHello);
  }
  ~LoopHarness() {
    CloseDaemonEnd();
    if (exit_code_.valid()) exit_code_.wait();
    ::close(fds_[1]);
  }

  StatusOr<Frame> Call(std::uint64_t id, std::string payload) {
    Frame job;
    job.kind = FrameKind::kJob;
    job.job_id = id;
    job.deadline_ns = ToMonotonicNs(Clock::now() + std::chrono::seconds(5));
    job.payload = std::move(payload);
    if (Status sent = WriteFrame(fds_[0], job); !sent.ok()) return sent;
    return ReadFrame(fds_[0]);
  }
  void CloseDaemonEnd() {
    if (fds_[0] >= 0) ::close(fds_[0]);
    fds_[0] = -1;
  }
  int daemon_fd() const { return fds_[0]; }
  int WaitForExit() {
    EXPECT_EQ(exit_code_.wait_for(std::chrono::seconds(10)), std::future_status::ready);
    return exit_code_.get();
  }

 private:
  int fds_[2] = {-1, -1};
  std::future<int> exit_code_;
};

TEST(WorkerLoopTest, RepliesToEachJobAndExitsZeroWhenTheDaemonCloses) {
  LoopHarness loop([](const WorkerJob& job) {
    return WorkerReply{Status(), "id=" + std::to_string(job.id) + " " + job.payload};
  });
  for (std::uint64_t id = 1; id <= 3; ++id) {
    StatusOr<Frame> reply = loop.Call(id, "hello");
    ASSERT_TRUE(reply.ok()) << reply.status().ToString();
    EXPECT_EQ(reply->kind, FrameKind::kReply);
    EXPECT_EQ(reply->job_id, id);
    EXPECT_EQ(reply->payload, "id=" + std::to_string(id) + " hello");
  }
  loop.CloseDaemonEnd();
  EXPECT_EQ(loop.WaitForExit(), kWorkerExitShutdown);
}

TEST(WorkerLoopTest, PassesTheDeadlineThrough) {
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  std::promise<Clock::time_point> seen;
  LoopHarness loop([&](const WorkerJob& job) {
    seen.set_value(job.deadline);
    return WorkerReply{};
  });
  Frame job;
  job.kind = FrameKind::kJob;
  job.job_id = 1;
  job.deadline_ns = ToMonotonicNs(deadline);
  ASSERT_TRUE(WriteFrame(loop.daemon_fd(), job).ok());
  ASSERT_TRUE(ReadFrame(loop.daemon_fd()).ok());
  EXPECT_EQ(seen.get_future().get(), deadline);
}

TEST(WorkerLoopTest, HandlerFailureKeepsItsStatusAndPayload) {
  LoopHarness loop([](const WorkerJob&) {
    return WorkerReply{Status(StatusCode::kInvalidArgument, "bad", "/a"), "why"};
  });
  StatusOr<Frame> reply = loop.Call(1, "");
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply->status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(reply->status.field(), "/a");
  EXPECT_EQ(reply->payload, "why");
}

TEST(WorkerLoopTest, HandlerExceptionsBecomeInternalReplies) {
  int calls = 0;
  LoopHarness loop([&](const WorkerJob&) -> WorkerReply {
    ++calls;
    if (calls == 1) throw std::runtime_error("boom");
    if (calls == 2) throw 42;
    return WorkerReply{Status(), "still serving"};
  });
  StatusOr<Frame> first = loop.Call(1, "");
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->status.code(), StatusCode::kInternal);
  EXPECT_THAT(first->status.message(), HasSubstr("boom"));
  StatusOr<Frame> second = loop.Call(2, "");
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->status.code(), StatusCode::kInternal);
  StatusOr<Frame> third = loop.Call(3, "");
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third->payload, "still serving");
}

TEST(WorkerLoopTest, GarbageOnTheSocketEndsTheLoopWithAnError) {
  LoopHarness loop([](const WorkerJob&) { return WorkerReply{}; });
  const std::string garbage = std::string("\x03\x00\x00\x00", 4) + "abc";
  ASSERT_EQ(::write(loop.daemon_fd(), garbage.data(), garbage.size()), static_cast<ssize_t>(garbage.size()));
  EXPECT_EQ(loop.WaitForExit(), kWorkerExitStreamError);
}

TEST(WorkerLoopTest, NotAPoolSocketExitsTwo) {
  EXPECT_EQ(RunWorkerLoop(-1, [](const WorkerJob&) { return WorkerReply{}; }), kWorkerExitNotAPoolWorker);
}

}  // namespace
}  // namespace drc::pool
