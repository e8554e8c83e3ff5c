// WorkerPool tested end to end with real worker processes (pool_test_worker),
// sharing the helpers below; one file past 600 lines for that reason. The
// queue policies alone are tested without processes in job_queue_test.cc.
#include "server/pool/worker_pool.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/pool/frame.h"
#include "common/sanitizers.h"

#ifndef DRC_POOL_TEST_WORKER
#error "DRC_POOL_TEST_WORKER must name the pool_test_worker executable"
#endif

namespace drc::pool {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using ::testing::HasSubstr;
using SteadyClock = std::chrono::steady_clock;

// Every wait in these tests is bounded: a pool bug fails a test, never hangs it.
constexpr milliseconds kGenerousWait{10000};

WorkerPoolOptions TestOptions(int workers) {
  WorkerPoolOptions options;
  options.workers = workers;
  options.queue_capacity = 64;
  options.worker_argv = {DRC_POOL_TEST_WORKER};
  options.kill_grace = milliseconds(300);
  options.restart_backoff = milliseconds(20);
  return options;
}

std::unique_ptr<WorkerPool> StartPool(WorkerPoolOptions options) {
  StatusOr<std::unique_ptr<WorkerPool>> pool = WorkerPool::Start(std::move(options));
  EXPECT_TRUE(pool.ok()) << pool.status().ToString();
  if (!pool.ok()) return nullptr;
  return std::move(*pool);
}

JobSpec Spec(std::string payload, milliseconds deadline_in = seconds(20),
             JobPriority priority = JobPriority::kInteractive, std::string key = "") {
  JobSpec spec;
  spec.payload = std::move(payload);
  spec.deadline = SteadyClock::now() + deadline_in;
  spec.priority = priority;
  spec.affinity_key = std::move(key);
  return spec;
}

JobOutcome Await(JobTicket& ticket, milliseconds limit = kGenerousWait) {
  if (ticket.outcome.wait_for(limit) != std::future_status::ready) {
    ADD_FAILURE() << "job " << ticket.id << " gave no outcome within " << limit.count() << " ms";
    JobOutcome timeout;
    timeout.status = Status(StatusCode::kInternal, "test timed out waiting");
    return timeout;
  }
  return ticket.outcome.get();
}

bool WaitUntil(const std::function<bool()>& condition, milliseconds limit = kGenerousWait) {
  const auto give_up = SteadyClock::now() + limit;
  while (SteadyClock::now() < give_up) {
    if (condition()) return true;
    std::this_thread::sleep_for(milliseconds(2));
  }
  return condition();
}

bool WaitForRunning(const WorkerPool& pool, int running) {
  return WaitUntil([&] { return pool.Stats().jobs_running == running; });
}

std::string WorkerPid(WorkerPool& pool) {
  JobTicket ticket = pool.Submit(Spec("pid"));
  JobOutcome outcome = Await(ticket);
  EXPECT_TRUE(outcome.status.ok()) << outcome.status.ToString();
  return outcome.payload;
}

// A "span:MS" reply: when the worker ran the job, and which process did.
struct Span {
  long long start_ns = 0;
  long long end_ns = 0;
  long long pid = 0;
};

Span ParseSpan(const JobOutcome& outcome) {
  EXPECT_TRUE(outcome.status.ok()) << outcome.status.ToString();
  Span span;
  std::istringstream in(outcome.payload);
  in >> span.start_ns >> span.end_ns >> span.pid;
  return span;
}

int MaxOverlap(const std::vector<Span>& spans) {
  std::vector<std::pair<long long, int>> events;
  for (const Span& span : spans) {
    events.emplace_back(span.start_ns, +1);
    events.emplace_back(span.end_ns, -1);
  }
  std::sort(events.begin(), events.end());  // an end sorts before a start at the same instant
  int now = 0;
  int most = 0;
  for (const auto& [time, delta] : events) {
    now += delta;
    most = std::max(most, now);
  }
  return most;
}

class PoolSizeTest : public ::testing::TestWithParam<int> {};

TEST_P(PoolSizeTest, EchoRoundTrip) {
  auto pool = StartPool(TestOptions(GetParam()));
  ASSERT_NE(pool, nullptr);
  EXPECT_TRUE(pool->Healthy());
  EXPECT_EQ(pool->Stats().workers_alive, GetParam());
  std::vector<JobTicket> tickets;
  for (int i = 0; i < 20; ++i) tickets.push_back(pool->Submit(Spec("echo:message " + std::to_string(i))));
  for (int i = 0; i < 20; ++i) {
    EXPECT_GT(tickets[i].id, 0u);
    JobOutcome outcome = Await(tickets[i]);
    ASSERT_TRUE(outcome.status.ok()) << outcome.status.ToString();
    EXPECT_EQ(outcome.payload, "message " + std::to_string(i));
    EXPECT_GE(outcome.worker, 0);
    EXPECT_LT(outcome.worker, GetParam());
    EXPECT_GE(outcome.queue_ms, 0);
    EXPECT_GE(outcome.run_ms, 0);
  }
  EXPECT_EQ(pool->Stats().jobs_completed_total, 20u);
}

TEST_P(PoolSizeTest, NeverMoreJobsAtOnceThanWorkers) {
  auto pool = StartPool(TestOptions(GetParam()));
  ASSERT_NE(pool, nullptr);
  std::vector<JobTicket> tickets;
  for (int i = 0; i < 8; ++i) tickets.push_back(pool->Submit(Spec("span:40")));
  std::vector<Span> spans;
  for (JobTicket& ticket : tickets) spans.push_back(ParseSpan(Await(ticket)));
  EXPECT_LE(MaxOverlap(spans), GetParam());
}

INSTANTIATE_TEST_SUITE_P(OneAndTwoWorkers, PoolSizeTest, ::testing::Values(1, 2));

TEST(WorkerPoolTest, TwoWorkersRunTwoJobsAtOnce) {
  auto pool = StartPool(TestOptions(2));
  ASSERT_NE(pool, nullptr);
  const auto start = SteadyClock::now();
  JobTicket first = pool->Submit(Spec("sleep:300"));
  JobTicket second = pool->Submit(Spec("sleep:300"));
  JobOutcome a = Await(first);
  JobOutcome b = Await(second);
  const auto elapsed = SteadyClock::now() - start;
  EXPECT_TRUE(a.status.ok()) << a.status.ToString();
  EXPECT_TRUE(b.status.ok()) << b.status.ToString();
  EXPECT_NE(a.worker, b.worker);
  // Serial would be >= 600 ms; the margin is for a busy machine.
  EXPECT_LT(elapsed, milliseconds(550));
}

TEST(WorkerPoolTest, ConcurrentSubmittersAllGetTheirOwnAnswers) {
  auto pool = StartPool(TestOptions(2));
  ASSERT_NE(pool, nullptr);
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 50; ++i) {
        const std::string text = std::to_string(t) + "/" + std::to_string(i);
        JobTicket ticket = pool->Submit(Spec("echo:" + text, seconds(20), i % 2 ? JobPriority::kBatch
                                                                                  : JobPriority::kInteractive,
                                             i % 3 == 0 ? "key" + std::to_string(t) : ""));
        JobOutcome outcome = Await(ticket);
        if (!outcome.status.ok() || outcome.payload != text) ++wrong;
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(wrong.load(), 0);
  EXPECT_EQ(pool->Stats().jobs_completed_total, 200u);
}

TEST(WorkerPoolTest, FullQueueIsResourceExhaustedAtOnce) {
  WorkerPoolOptions options = TestOptions(1);
  options.queue_capacity = 2;
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  JobTicket running = pool->Submit(Spec("sleep:3000"));
  ASSERT_TRUE(WaitForRunning(*pool, 1));
  JobTicket queued1 = pool->Submit(Spec("echo:1"));
  JobTicket queued2 = pool->Submit(Spec("echo:2"));
  JobTicket rejected = pool->Submit(Spec("echo:3"));
  ASSERT_EQ(rejected.outcome.wait_for(milliseconds(0)), std::future_status::ready);
  EXPECT_EQ(rejected.id, 0u);
  EXPECT_EQ(rejected.outcome.get().status.code(), StatusCode::kResourceExhausted);
  const PoolStats stats = pool->Stats();
  EXPECT_EQ(stats.queued_interactive, 2);
  EXPECT_EQ(stats.rejected_queue_full_total, 1u);
  EXPECT_TRUE(pool->Cancel(running.id));
  EXPECT_EQ(Await(queued1).payload, "1");
  EXPECT_EQ(Await(queued2).payload, "2");
}

TEST(WorkerPoolTest, InteractiveJobRunsBeforeEarlierBatchJobs) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  JobTicket blocker = pool->Submit(Spec("sleep:200"));
  ASSERT_TRUE(WaitForRunning(*pool, 1));
  JobTicket batch1 = pool->Submit(Spec("span:5", seconds(20), JobPriority::kBatch));
  JobTicket batch2 = pool->Submit(Spec("span:5", seconds(20), JobPriority::kBatch));
  JobTicket interactive = pool->Submit(Spec("span:5", seconds(20), JobPriority::kInteractive));
  EXPECT_EQ(pool->Stats().queued_batch, 2);
  EXPECT_EQ(pool->Stats().queued_interactive, 1);
  EXPECT_TRUE(Await(blocker).status.ok());
  const Span first_batch = ParseSpan(Await(batch1));
  const Span second_batch = ParseSpan(Await(batch2));
  const Span urgent = ParseSpan(Await(interactive));
  EXPECT_LT(urgent.end_ns, first_batch.start_ns + 1);
  EXPECT_LT(first_batch.end_ns, second_batch.start_ns + 1);  // FIFO within a priority
}

TEST(WorkerPoolTest, SameAffinityKeyRunsInOrderAndNeverConcurrently) {
  auto pool = StartPool(TestOptions(2));
  ASSERT_NE(pool, nullptr);
  const std::vector<std::string> keys = {"controller-a", "controller-b", "controller-c"};
  std::map<std::string, std::vector<JobTicket>> by_key;
  std::vector<JobTicket> unkeyed;
  for (int round = 0; round < 5; ++round) {
    for (const std::string& key : keys) {
      // Mixed priorities: order within a key is submission order regardless.
      const JobPriority priority = (round % 2 == 0) ? JobPriority::kBatch : JobPriority::kInteractive;
      by_key[key].push_back(pool->Submit(Spec("span:15", seconds(20), priority, key)));
    }
    unkeyed.push_back(pool->Submit(Spec("span:5")));
  }
  for (auto& [key, tickets] : by_key) {
    std::vector<Span> spans;
    for (JobTicket& ticket : tickets) spans.push_back(ParseSpan(Await(ticket)));
    for (std::size_t i = 1; i < spans.size(); ++i) {
      EXPECT_LE(spans[i - 1].end_ns, spans[i].start_ns) << key << " job " << i << " started before job " << i - 1
                                                         << " ended";
    }
  }
  for (JobTicket& ticket : unkeyed) EXPECT_TRUE(Await(ticket).status.ok());
}

TEST(WorkerPoolTest, AffinityKeyStaysOnTheWorkerThatRanItLast) {
  auto pool = StartPool(TestOptions(2));
  ASSERT_NE(pool, nullptr);
  std::set<long long> pids;
  for (int i = 0; i < 8; ++i) {
    JobTicket ticket = pool->Submit(Spec("span:1", seconds(20), JobPriority::kInteractive, "controller-x"));
    pids.insert(ParseSpan(Await(ticket)).pid);
  }
  EXPECT_EQ(pids.size(), 1u) << "a key's jobs moved between idle workers";
}

TEST(WorkerPoolTest, BusyPreferredWorkerDoesNotBlockTheKey) {
  auto pool = StartPool(TestOptions(2));
  ASSERT_NE(pool, nullptr);
  // Whichever worker takes the unkeyed sleep, the key's next job must start
  // at once on a free worker: on its own if free, else on the other one.
  // Several rounds so that the sleep lands on the key's worker at least once
  // in practice.
  for (int round = 0; round < 4; ++round) {
    JobTicket warm = pool->Submit(Spec("pid", seconds(20), JobPriority::kInteractive, "k"));
    ASSERT_TRUE(Await(warm).status.ok());
    JobTicket occupy = pool->Submit(Spec("sleep:1500"));
    ASSERT_TRUE(WaitForRunning(*pool, 1));
    const auto start = SteadyClock::now();
    JobTicket probe = pool->Submit(Spec("pid", seconds(20), JobPriority::kInteractive, "k"));
    ASSERT_TRUE(Await(probe).status.ok());
    EXPECT_LT(SteadyClock::now() - start, milliseconds(1000)) << "the key waited for its busy worker";
    EXPECT_TRUE(Await(occupy).status.ok());
  }
}

TEST(WorkerPoolTest, WorkerHonouringTheDeadlineIsNotKilled) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  const std::string pid_before = WorkerPid(*pool);
  JobTicket ticket = pool->Submit(Spec("sleep:5000", milliseconds(200)));
  const JobOutcome outcome = Await(ticket, milliseconds(3000));
  EXPECT_EQ(outcome.status.code(), StatusCode::kDeadlineExceeded) << outcome.status.ToString();
  EXPECT_EQ(WorkerPid(*pool), pid_before);
  const PoolStats stats = pool->Stats();
  EXPECT_EQ(stats.deadline_kills_total, 0u);
  EXPECT_EQ(stats.restarts_total, 0u);
}

TEST(WorkerPoolTest, HungWorkerIsKilledAfterTheGraceAndReplaced) {
  WorkerPoolOptions options = TestOptions(1);
  options.kill_grace = milliseconds(200);
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  const std::string pid_before = WorkerPid(*pool);
  const auto start = SteadyClock::now();
  JobTicket hung = pool->Submit(Spec("hang:20000", milliseconds(200)));
  const JobOutcome outcome = Await(hung, milliseconds(3000));
  EXPECT_EQ(outcome.status.code(), StatusCode::kDeadlineExceeded) << outcome.status.ToString();
  EXPECT_LT(SteadyClock::now() - start, milliseconds(2000)) << "the caller waited past the deadline";
  const std::string pid_after = WorkerPid(*pool);
  EXPECT_GE(SteadyClock::now() - start, milliseconds(400)) << "served before deadline + grace";
  EXPECT_NE(pid_after, pid_before);
  const PoolStats stats = pool->Stats();
  EXPECT_EQ(stats.deadline_kills_total, 1u);
  EXPECT_EQ(stats.restarts_total, 1u);
  EXPECT_EQ(stats.crashes_total, 0u);
  EXPECT_THAT(stats.last_worker_event, HasSubstr("did not stop"));
}

TEST(WorkerPoolTest, CrashFailsOnlyTheRunningJobAndTheWorkerIsReplaced) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  std::vector<std::string> events;
  JobTicket crash = pool->Submit(Spec("crash"));
  std::vector<JobTicket> queued;
  for (int i = 0; i < 3; ++i) queued.push_back(pool->Submit(Spec("echo:" + std::to_string(i))));
  const JobOutcome crashed = Await(crash);
  EXPECT_EQ(crashed.status.code(), StatusCode::kUnavailable);
  EXPECT_THAT(crashed.status.message(), HasSubstr("worker 0 crashed (signal 6, SIGABRT)"));
  EXPECT_EQ(crashed.worker, 0);
  for (int i = 0; i < 3; ++i) {
    const JobOutcome outcome = Await(queued[i]);
    EXPECT_TRUE(outcome.status.ok()) << outcome.status.ToString();
    EXPECT_EQ(outcome.payload, std::to_string(i));
  }
  const PoolStats stats = pool->Stats();
  EXPECT_EQ(stats.crashes_total, 1u);
  EXPECT_EQ(stats.restarts_total, 1u);
  EXPECT_TRUE(pool->Healthy());
}

TEST(WorkerPoolTest, WorkerExitingMidJobIsReported) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  JobTicket ticket = pool->Submit(Spec("exit:3"));
  const JobOutcome outcome = Await(ticket);
  EXPECT_EQ(outcome.status.code(), StatusCode::kUnavailable);
  EXPECT_THAT(outcome.status.message(), HasSubstr("exited (code 3)"));
  JobTicket next = pool->Submit(Spec("echo:after"));
  EXPECT_EQ(Await(next).payload, "after");
}

TEST(WorkerPoolTest, JobPastTheMemoryLimitIsAnsweredAsACrash) {
  if (kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer reserves more address space than any RLIMIT_AS";
  WorkerPoolOptions options = TestOptions(1);
  options.worker_memory_bytes = std::uint64_t{256} << 20;
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  JobTicket within = pool->Submit(Spec("alloc:32"));
  EXPECT_EQ(Await(within).payload, "allocated");
  JobTicket past = pool->Submit(Spec("alloc:512"));
  const JobOutcome outcome = Await(past);
  EXPECT_EQ(outcome.status.code(), StatusCode::kUnavailable);
  EXPECT_THAT(outcome.status.message(), HasSubstr("worker 0 ran out of memory (exit code 4) while running job"));
  JobTicket next = pool->Submit(Spec("echo:after"));
  EXPECT_EQ(Await(next).payload, "after") << "the pool keeps serving with a fresh worker";
  const PoolStats stats = pool->Stats();
  EXPECT_EQ(stats.crashes_total, 1u);
  EXPECT_EQ(stats.restarts_total, 1u);
}

TEST(WorkerPoolTest, WorkerKilledWhileIdleIsReplaced) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  const pid_t pid = static_cast<pid_t>(std::stol(WorkerPid(*pool)));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  ASSERT_TRUE(WaitUntil([&] { return pool->Stats().restarts_total == 1; }));
  EXPECT_EQ(pool->Stats().crashes_total, 1u);
  EXPECT_NE(WorkerPid(*pool), std::to_string(pid));
}

TEST(WorkerPoolTest, HandlerFailuresPassThroughAndTheWorkerStays) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  const std::string pid_before = WorkerPid(*pool);
  JobTicket failed = pool->Submit(Spec("fail:bad input"));
  const JobOutcome failure = Await(failed);
  EXPECT_EQ(failure.status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(failure.status.message(), "bad input");
  EXPECT_EQ(failure.status.field(), "/x");
  EXPECT_EQ(failure.payload, "details");
  JobTicket thrown = pool->Submit(Spec("throw"));
  const JobOutcome exception = Await(thrown);
  EXPECT_EQ(exception.status.code(), StatusCode::kInternal);
  EXPECT_THAT(exception.status.message(), HasSubstr("asked to throw"));
  EXPECT_EQ(WorkerPid(*pool), pid_before);
}

TEST(WorkerPoolTest, OversizedPayloadsAreResourceExhausted) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  JobTicket too_big = pool->Submit(Spec(std::string(kMaxFrameBytes, 'x')));
  ASSERT_EQ(too_big.outcome.wait_for(milliseconds(0)), std::future_status::ready);
  EXPECT_EQ(too_big.outcome.get().status.code(), StatusCode::kResourceExhausted);
  JobTicket big_reply = pool->Submit(Spec("big:" + std::to_string(kMaxFrameBytes)));
  const JobOutcome outcome = Await(big_reply);
  EXPECT_EQ(outcome.status.code(), StatusCode::kResourceExhausted) << outcome.status.ToString();
  JobTicket after = pool->Submit(Spec("echo:ok"));
  EXPECT_EQ(Await(after).payload, "ok");
}

TEST(WorkerPoolTest, CancelRunningJobKillsAndReplacesItsWorker) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  const std::string pid_before = WorkerPid(*pool);
  JobTicket running = pool->Submit(Spec("hang:20000"));
  ASSERT_TRUE(WaitForRunning(*pool, 1));
  EXPECT_TRUE(pool->Cancel(running.id));
  const JobOutcome outcome = Await(running, milliseconds(3000));
  EXPECT_EQ(outcome.status.code(), StatusCode::kCancelled) << outcome.status.ToString();
  EXPECT_NE(WorkerPid(*pool), pid_before);
  const PoolStats stats = pool->Stats();
  EXPECT_EQ(stats.cancel_kills_total, 1u);
  EXPECT_EQ(stats.restarts_total, 1u);
  EXPECT_FALSE(pool->Cancel(running.id));
}

TEST(WorkerPoolTest, CancelQueuedJobAnswersAtOnce) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  JobTicket blocker = pool->Submit(Spec("sleep:300"));
  ASSERT_TRUE(WaitForRunning(*pool, 1));
  JobTicket queued = pool->Submit(Spec("echo:never", seconds(20), JobPriority::kBatch, "key"));
  JobTicket after = pool->Submit(Spec("echo:after", seconds(20), JobPriority::kBatch, "key"));
  EXPECT_TRUE(pool->Cancel(queued.id));
  ASSERT_EQ(queued.outcome.wait_for(milliseconds(0)), std::future_status::ready);
  EXPECT_EQ(queued.outcome.get().status.code(), StatusCode::kCancelled);
  EXPECT_FALSE(pool->Cancel(queued.id));
  EXPECT_FALSE(pool->Cancel(999999));
  EXPECT_TRUE(Await(blocker).status.ok());
  EXPECT_EQ(Await(after).payload, "after");  // the key is not stuck behind the cancelled job
  EXPECT_EQ(pool->Stats().restarts_total, 0u);
}

TEST(WorkerPoolTest, QueuedJobPastItsDeadlineFailsWhileWorkersAreBusy) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  JobTicket blocker = pool->Submit(Spec("sleep:2000"));
  ASSERT_TRUE(WaitForRunning(*pool, 1));
  JobTicket late = pool->Submit(Spec("echo:late", milliseconds(100)));
  ASSERT_EQ(late.outcome.wait_for(milliseconds(1500)), std::future_status::ready)
      << "the queued job's deadline was not enforced while the worker was busy";
  const JobOutcome outcome = late.outcome.get();
  EXPECT_EQ(outcome.status.code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(outcome.worker, -1);
  EXPECT_EQ(pool->Stats().expired_in_queue_total, 1u);
  EXPECT_TRUE(Await(blocker).status.ok());
  JobTicket past = pool->Submit(Spec("echo:past", milliseconds(-1)));
  ASSERT_EQ(past.outcome.wait_for(milliseconds(0)), std::future_status::ready);
  EXPECT_EQ(past.outcome.get().status.code(), StatusCode::kDeadlineExceeded);
}

TEST(WorkerPoolTest, ShutdownLetsRunningJobsFinishAndFailsQueuedOnes) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  const pid_t pid = static_cast<pid_t>(std::stol(WorkerPid(*pool)));
  JobTicket running = pool->Submit(Spec("sleep:300"));
  ASSERT_TRUE(WaitForRunning(*pool, 1));
  JobTicket queued1 = pool->Submit(Spec("echo:1"));
  JobTicket queued2 = pool->Submit(Spec("echo:2", seconds(20), JobPriority::kBatch));
  const auto start = SteadyClock::now();
  pool->Shutdown(milliseconds(5000));
  EXPECT_LT(SteadyClock::now() - start, milliseconds(4000));
  EXPECT_TRUE(Await(running, milliseconds(0)).status.ok());
  EXPECT_EQ(Await(queued1, milliseconds(0)).status.code(), StatusCode::kUnavailable);
  EXPECT_EQ(Await(queued2, milliseconds(0)).status.code(), StatusCode::kUnavailable);
  JobTicket refused = pool->Submit(Spec("echo:late"));
  EXPECT_EQ(Await(refused, milliseconds(0)).status.code(), StatusCode::kUnavailable);
  EXPECT_FALSE(pool->Healthy());
  EXPECT_EQ(pool->Stats().workers_alive, 0);
  EXPECT_EQ(::kill(pid, 0), -1) << "the worker was not reaped";
  pool->Shutdown(milliseconds(5000));  // idempotent
}

TEST(WorkerPoolTest, ShutdownKillsJobsThatOutliveTheGrace) {
  auto pool = StartPool(TestOptions(2));
  ASSERT_NE(pool, nullptr);
  JobTicket hung1 = pool->Submit(Spec("hang:20000"));
  JobTicket hung2 = pool->Submit(Spec("hang:20000"));
  ASSERT_TRUE(WaitForRunning(*pool, 2));
  const auto start = SteadyClock::now();
  pool->Shutdown(milliseconds(100));
  EXPECT_LT(SteadyClock::now() - start, milliseconds(3000));
  EXPECT_EQ(Await(hung1, milliseconds(0)).status.code(), StatusCode::kUnavailable);
  EXPECT_EQ(Await(hung2, milliseconds(0)).status.code(), StatusCode::kUnavailable);
}

TEST(WorkerPoolTest, DestructorShutsDownWithJobsInFlight) {
  JobTicket hung;
  JobTicket queued;
  {
    auto pool = StartPool(TestOptions(1));
    ASSERT_NE(pool, nullptr);
    hung = pool->Submit(Spec("hang:20000"));
    queued = pool->Submit(Spec("echo:x"));
    ASSERT_TRUE(WaitForRunning(*pool, 1));
  }
  EXPECT_EQ(Await(hung, milliseconds(0)).status.code(), StatusCode::kUnavailable);
  EXPECT_EQ(Await(queued, milliseconds(0)).status.code(), StatusCode::kUnavailable);
}

TEST(WorkerPoolTest, WorkerInheritsOnlyStdioAndItsSocket) {
  const int leaked = ::open("/dev/null", O_RDONLY);  // deliberately without O_CLOEXEC
  ASSERT_GE(leaked, 0);
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  JobTicket ticket = pool->Submit(Spec("fds"));
  EXPECT_EQ(Await(ticket).payload, "0 1 2 3");
  ::close(leaked);
}

TEST(WorkerPoolTest, StartFailsClearlyForAMissingProgram) {
  WorkerPoolOptions options = TestOptions(2);
  options.worker_argv = {"/nonexistent/drc-worker", "--worker"};
  StatusOr<std::unique_ptr<WorkerPool>> pool = WorkerPool::Start(options);
  ASSERT_FALSE(pool.ok());
  EXPECT_EQ(pool.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(pool.status().message(), HasSubstr("/nonexistent/drc-worker"));
  EXPECT_THAT(pool.status().message(), HasSubstr("No such file or directory"));
}

TEST(WorkerPoolTest, StartFailsClearlyForAProgramThatIsNotAWorker) {
  WorkerPoolOptions options = TestOptions(1);
  options.worker_argv = {"/bin/true"};
  StatusOr<std::unique_ptr<WorkerPool>> pool = WorkerPool::Start(options);
  ASSERT_FALSE(pool.ok());
  EXPECT_EQ(pool.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(pool.status().message(), HasSubstr("did not become ready"));
  EXPECT_THAT(pool.status().message(), HasSubstr("exited (code 0)"));
}

TEST(WorkerPoolTest, InvalidOptionsAreRejected) {
  WorkerPoolOptions options = TestOptions(3);
  Status valid = options.Validate();
  EXPECT_EQ(valid.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(valid.message(), HasSubstr("1 or 2"));
  EXPECT_EQ(WorkerPool::Start(options).status().code(), StatusCode::kInvalidArgument);
  options = TestOptions(1);
  options.worker_argv = {"drcd"};
  valid = options.Validate();
  EXPECT_EQ(valid.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(valid.message(), HasSubstr("'/'"));
  options.worker_argv.clear();
  EXPECT_EQ(options.Validate().code(), StatusCode::kInvalidArgument);
  options = TestOptions(1);
  options.queue_capacity = 0;
  EXPECT_EQ(options.Validate().code(), StatusCode::kInvalidArgument);
  options = TestOptions(1);
  options.kill_grace = milliseconds(-1);
  EXPECT_EQ(options.Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(TestOptions(2).Validate().ok());
}

TEST(WorkerPoolTest, LogEventReportsSupervision) {
  WorkerPoolOptions options = TestOptions(1);
  std::mutex mu;
  std::vector<std::string> lines;
  options.log_event = [&](const std::string& line) {
    std::lock_guard lock(mu);
    lines.push_back(line);
  };
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  JobTicket crash = pool->Submit(Spec("crash"));
  Await(crash);
  pool->Shutdown(milliseconds(1000));
  std::lock_guard lock(mu);
  ASSERT_FALSE(lines.empty());
  EXPECT_THAT(lines[0], HasSubstr("SIGABRT"));
}

// Run with --gtest_also_run_disabled_tests to print the pool's overhead per
// echo job (submit, frame to the worker, reply, future); not asserted.
TEST(WorkerPoolTest, DISABLED_EchoRoundTripOverhead) {
  auto pool = StartPool(TestOptions(1));
  ASSERT_NE(pool, nullptr);
  std::vector<double> micros;
  for (int i = 0; i < 1100; ++i) {
    const auto start = SteadyClock::now();
    JobTicket ticket = pool->Submit(Spec("echo:{\"x\":[1,2,3]}"));
    ASSERT_TRUE(Await(ticket).status.ok());
    if (i >= 100) micros.push_back(std::chrono::duration<double, std::micro>(SteadyClock::now() - start).count());
  }
  std::sort(micros.begin(), micros.end());
  std::printf("echo round trip over %zu jobs: median %.1f us, p90 %.1f us, p99 %.1f us, max %.1f us\n",
              micros.size(), micros[micros.size() / 2], micros[micros.size() * 9 / 10],
              micros[micros.size() * 99 / 100], micros.back());
}

}  // namespace
}  // namespace drc::pool
