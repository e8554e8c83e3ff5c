#include "server/pool/job_queue.h"

#include <chrono>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::pool {
namespace {

using std::chrono::milliseconds;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// The queue never reads the clock; these tests pick their own instants.
const Clock::time_point kNow = Clock::time_point() + std::chrono::hours(1);

PendingJobPtr Job(std::string payload, JobPriority priority = JobPriority::kInteractive, std::string key = "",
                  Clock::time_point deadline = Clock::time_point::max()) {
  auto job = std::make_unique<PendingJob>();
  job->spec.payload = std::move(payload);
  job->spec.priority = priority;
  job->spec.affinity_key = std::move(key);
  job->spec.deadline = deadline;
  return job;
}

std::uint64_t Push(JobQueue& queue, PendingJobPtr job) {
  StatusOr<std::uint64_t> id = queue.Push(std::move(job));
  EXPECT_TRUE(id.ok()) << id.status().ToString();
  return id.ok() ? *id : 0;
}

// Takes a job for `worker` and returns its payload ("" when none may run).
std::string TakePayload(JobQueue& queue, int worker, PendingJobPtr* taken = nullptr) {
  PendingJobPtr job = queue.TakeFor(worker);
  if (!job) return "";
  std::string payload = job->spec.payload;
  if (taken != nullptr) *taken = std::move(job);
  return payload;
}

std::vector<std::string> Payloads(const std::vector<PendingJobPtr>& jobs) {
  std::vector<std::string> payloads;
  for (const auto& job : jobs) payloads.push_back(job->spec.payload);
  return payloads;
}

JobQueue AliveQueue(int workers, std::size_t capacity = 64, std::size_t remembered_keys = 4096) {
  JobQueue queue(workers, capacity, remembered_keys);
  for (int worker = 0; worker < workers; ++worker) queue.SetAlive(worker, true);
  return queue;
}

// Two live workers; job "k1" of key "k" ran on worker 1 and was answered,
// so "k" prefers worker 1.
JobQueue QueueWhereKeyRanLastOnWorker1() {
  JobQueue queue = AliveQueue(2);
  Push(queue, Job("k1", JobPriority::kInteractive, "k"));
  EXPECT_EQ(TakePayload(queue, 1), "k1");
  queue.Finish(1, true);
  return queue;
}

TEST(JobQueueTest, IdsCountUpInSubmissionOrder) {
  JobQueue queue = AliveQueue(1);
  EXPECT_EQ(Push(queue, Job("a")), 1u);
  EXPECT_EQ(Push(queue, Job("b", JobPriority::kBatch)), 2u);
  EXPECT_EQ(Push(queue, Job("c")), 3u);
  EXPECT_EQ(queue.size(), 3u);
  EXPECT_EQ(queue.Waiting(JobPriority::kInteractive), 2u);
  EXPECT_EQ(queue.Waiting(JobPriority::kBatch), 1u);
}

TEST(JobQueueTest, InteractiveBeforeEarlierBatchAndFifoWithinAPriority) {
  JobQueue queue = AliveQueue(1);
  Push(queue, Job("batch 1", JobPriority::kBatch));
  Push(queue, Job("batch 2", JobPriority::kBatch));
  Push(queue, Job("interactive 1"));
  Push(queue, Job("interactive 2"));
  std::vector<std::string> order;
  for (int i = 0; i < 4; ++i) {
    order.push_back(TakePayload(queue, 0));
    queue.Finish(0, true);
  }
  EXPECT_THAT(order, ElementsAre("interactive 1", "interactive 2", "batch 1", "batch 2"));
  EXPECT_EQ(queue.TakeFor(0), nullptr);
}

TEST(JobQueueTest, TakenJobIsRecordedAsRunningUntilFinished) {
  JobQueue queue = AliveQueue(2);
  const std::uint64_t id = Push(queue, Job("a"));
  PendingJobPtr job;
  EXPECT_EQ(TakePayload(queue, 1, &job), "a");
  EXPECT_EQ(queue.Running(1), job.get());
  EXPECT_EQ(queue.Running(0), nullptr);
  EXPECT_EQ(queue.WorkerRunning(id), 1);
  EXPECT_EQ(queue.size(), 0u);
  queue.Finish(1, true);
  EXPECT_EQ(queue.Running(1), nullptr);
  EXPECT_EQ(queue.WorkerRunning(id), -1);
  EXPECT_TRUE(queue.Alive(1));
  queue.Finish(1, true);  // nothing runs: no-op
  EXPECT_TRUE(queue.Alive(1));
}

TEST(JobQueueTest, SameKeyRunsOneAtATimeInSubmissionOrder) {
  JobQueue queue = AliveQueue(2);
  Push(queue, Job("k1", JobPriority::kInteractive, "k"));
  Push(queue, Job("k2", JobPriority::kInteractive, "k"));
  Push(queue, Job("other"));
  EXPECT_EQ(TakePayload(queue, 0), "k1");
  // k2 must wait for k1, so worker 1 gets the job behind it.
  EXPECT_EQ(TakePayload(queue, 1), "other");
  queue.Finish(1, true);
  EXPECT_EQ(queue.TakeFor(1), nullptr);
  queue.Finish(0, true);
  EXPECT_EQ(TakePayload(queue, 0), "k2");
}

TEST(JobQueueTest, EarlierBatchJobOfAKeyBlocksALaterInteractiveOne) {
  JobQueue queue = AliveQueue(2);
  Push(queue, Job("batch k", JobPriority::kBatch, "k"));
  Push(queue, Job("interactive k", JobPriority::kInteractive, "k"));
  // The interactive job is first by priority but not first of its key.
  EXPECT_EQ(TakePayload(queue, 0), "batch k");
  EXPECT_EQ(queue.TakeFor(1), nullptr);
  queue.Finish(0, true);
  EXPECT_EQ(TakePayload(queue, 0), "interactive k");
}

TEST(JobQueueTest, KeyWaitsForItsFreeLastWorker) {
  JobQueue queue = QueueWhereKeyRanLastOnWorker1();
  Push(queue, Job("k2", JobPriority::kInteractive, "k"));
  Push(queue, Job("free"));
  // Worker 0 passes over k2 (worker 1 holds the key's cache and is free).
  EXPECT_EQ(TakePayload(queue, 0), "free");
  EXPECT_EQ(TakePayload(queue, 1), "k2");
}

TEST(JobQueueTest, KeyWaitsForItsBusyLastWorkerUpToTheAffinityWaitThenFallsBack) {
  JobQueue queue = QueueWhereKeyRanLastOnWorker1();
  Push(queue, Job("long"));
  EXPECT_EQ(TakePayload(queue, 1), "long");  // worker 1 is now busy
  const Clock::time_point submitted = Clock::now();
  PendingJobPtr k2 = Job("k2", JobPriority::kInteractive, "k");
  k2->submitted = submitted;
  Push(queue, std::move(k2));
  // Within the wait, worker 0 leaves it for worker 1 and says when to look again.
  Clock::time_point recheck;
  EXPECT_EQ(queue.TakeFor(0, submitted + std::chrono::milliseconds(4), &recheck), nullptr);
  EXPECT_EQ(recheck, submitted + JobQueue::kDefaultAffinityWait);
  // From then on worker 0 takes it.
  PendingJobPtr taken = queue.TakeFor(0, recheck, &recheck);
  ASSERT_NE(taken, nullptr);
  EXPECT_EQ(taken->spec.payload, "k2");
  EXPECT_EQ(recheck, Clock::time_point::max());
}

TEST(JobQueueTest, KeyRunsOnItsLastWorkerWhenItFreesUpWithinTheAffinityWait) {
  JobQueue queue = QueueWhereKeyRanLastOnWorker1();
  Push(queue, Job("long"));
  EXPECT_EQ(TakePayload(queue, 1), "long");
  PendingJobPtr k2 = Job("k2", JobPriority::kInteractive, "k");
  k2->submitted = Clock::now();
  Push(queue, std::move(k2));
  EXPECT_EQ(queue.TakeFor(0, Clock::now()), nullptr);
  queue.Finish(1, true);
  EXPECT_EQ(TakePayload(queue, 1), "k2");
}

TEST(JobQueueTest, WithNoAffinityWaitAKeyFallsBackAtOnce) {
  JobQueue queue(2, 64, 4096, std::chrono::milliseconds(0));
  queue.SetAlive(0, true);
  queue.SetAlive(1, true);
  Push(queue, Job("k1", JobPriority::kInteractive, "k"));
  EXPECT_EQ(TakePayload(queue, 1), "k1");
  queue.Finish(1, true);
  Push(queue, Job("long"));
  EXPECT_EQ(TakePayload(queue, 1), "long");
  PendingJobPtr k2 = Job("k2", JobPriority::kInteractive, "k");
  k2->submitted = Clock::now();
  Push(queue, std::move(k2));
  EXPECT_EQ(TakePayload(queue, 0), "k2");
}

TEST(JobQueueTest, KeyFallsBackToAnotherWorkerWhenItsLastOneIsDead) {
  JobQueue queue = QueueWhereKeyRanLastOnWorker1();
  queue.SetAlive(1, false);
  Push(queue, Job("k2", JobPriority::kInteractive, "k"));
  EXPECT_EQ(TakePayload(queue, 0), "k2");
}

TEST(JobQueueTest, AWorkerThatDiedKeepsNoPreference) {
  JobQueue queue = AliveQueue(2);
  Push(queue, Job("k1", JobPriority::kInteractive, "k"));
  EXPECT_EQ(TakePayload(queue, 1), "k1");
  queue.Finish(1, false);  // crashed or killed while running it
  EXPECT_FALSE(queue.Alive(1));
  queue.SetAlive(1, true);  // the replacement, with no cache
  Push(queue, Job("k2", JobPriority::kInteractive, "k"));
  EXPECT_EQ(TakePayload(queue, 0), "k2");
}

TEST(JobQueueTest, FullQueueRefusesAndRunningJobsDoNotCount) {
  JobQueue queue = AliveQueue(1, 2);
  Push(queue, Job("a"));
  Push(queue, Job("b"));
  StatusOr<std::uint64_t> refused = queue.Push(Job("c"));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(refused.status().message(), HasSubstr("full (2 jobs waiting)"));
  EXPECT_EQ(queue.size(), 2u);
  EXPECT_EQ(TakePayload(queue, 0), "a");
  EXPECT_EQ(Push(queue, Job("c")), 3u);  // a refused push takes no id
}

TEST(JobQueueTest, RequeuedJobGoesBackToItsPlaceAndFirstOfItsKey) {
  JobQueue queue = AliveQueue(2);
  Push(queue, Job("k1", JobPriority::kInteractive, "k"));
  Push(queue, Job("plain"));
  Push(queue, Job("k2", JobPriority::kInteractive, "k"));
  PendingJobPtr job;
  EXPECT_EQ(TakePayload(queue, 1, &job), "k1");
  queue.Requeue(1, std::move(job));
  EXPECT_FALSE(queue.Alive(1));
  EXPECT_EQ(queue.Running(1), nullptr);
  EXPECT_EQ(queue.size(), 3u);
  EXPECT_EQ(TakePayload(queue, 0), "k1");
  queue.Finish(0, true);
  EXPECT_EQ(TakePayload(queue, 0), "plain");
  queue.Finish(0, true);
  EXPECT_EQ(TakePayload(queue, 0), "k2");
}

TEST(JobQueueTest, RemovedJobLetsTheNextJobOfItsKeyRun) {
  JobQueue queue = AliveQueue(1);
  const std::uint64_t first = Push(queue, Job("k1", JobPriority::kBatch, "k"));
  Push(queue, Job("k2", JobPriority::kInteractive, "k"));
  PendingJobPtr removed = queue.Remove(first);
  ASSERT_NE(removed, nullptr);
  EXPECT_EQ(removed->spec.payload, "k1");
  EXPECT_EQ(queue.Remove(first), nullptr);
  EXPECT_EQ(queue.Remove(99), nullptr);
  EXPECT_EQ(TakePayload(queue, 0), "k2");
}

TEST(JobQueueTest, RunningJobCannotBeRemoved) {
  JobQueue queue = AliveQueue(1);
  const std::uint64_t id = Push(queue, Job("a"));
  PendingJobPtr job = queue.TakeFor(0);
  EXPECT_EQ(queue.Remove(id), nullptr);
  EXPECT_EQ(queue.WorkerRunning(id), 0);
}

TEST(JobQueueTest, TakeExpiredRemovesPassedDeadlinesAndNamesTheNextOne) {
  JobQueue queue = AliveQueue(1);
  Push(queue, Job("late", JobPriority::kInteractive, "k", kNow - milliseconds(1)));
  Push(queue, Job("now", JobPriority::kBatch, "", kNow));
  Push(queue, Job("soon", JobPriority::kBatch, "", kNow + milliseconds(50)));
  Push(queue, Job("k later", JobPriority::kBatch, "k", kNow + milliseconds(10)));
  Push(queue, Job("never"));
  Clock::time_point earliest;
  EXPECT_THAT(Payloads(queue.TakeExpired(kNow, &earliest)), ElementsAre("late", "now"));
  EXPECT_EQ(earliest, kNow + milliseconds(10));
  EXPECT_EQ(queue.size(), 3u);
  // The key's expired job no longer blocks its next one.
  EXPECT_EQ(TakePayload(queue, 0), "never");
  queue.Finish(0, true);
  EXPECT_EQ(TakePayload(queue, 0), "soon");
  queue.Finish(0, true);
  EXPECT_TRUE(queue.TakeExpired(kNow, &earliest).empty());
  EXPECT_EQ(earliest, kNow + milliseconds(10));
  EXPECT_EQ(TakePayload(queue, 0), "k later");
  EXPECT_TRUE(queue.TakeExpired(kNow, &earliest).empty());
  EXPECT_EQ(earliest, Clock::time_point::max());
}

TEST(JobQueueTest, DrainEmptiesTheQueueAndKeepsOnlyRunningKeys) {
  JobQueue queue = AliveQueue(1);
  Push(queue, Job("running", JobPriority::kInteractive, "r"));
  Push(queue, Job("batch", JobPriority::kBatch, "b"));
  Push(queue, Job("interactive", JobPriority::kInteractive, "i"));
  PendingJobPtr running = queue.TakeFor(0);
  ASSERT_NE(running, nullptr);
  EXPECT_THAT(Payloads(queue.Drain()), ElementsAre("interactive", "batch"));
  EXPECT_EQ(queue.size(), 0u);
  EXPECT_EQ(queue.TrackedKeys(), 1u);
  queue.Finish(0, true);
  EXPECT_EQ(queue.TakeFor(0), nullptr);
}

TEST(JobQueueTest, IdleKeysAreRememberedOnlyUpToTheBound) {
  JobQueue queue = AliveQueue(1, 64, 2);
  for (const char* key : {"a", "b", "c", "d"}) {
    Push(queue, Job(key, JobPriority::kInteractive, key));
    EXPECT_EQ(TakePayload(queue, 0), key);
    queue.Finish(0, true);
  }
  EXPECT_EQ(queue.TrackedKeys(), 2u);  // "a" and "b"; "c" and "d" were over the bound
  // Keys without a preference are never kept.
  JobQueue plain = AliveQueue(1);
  Push(plain, Job("x", JobPriority::kInteractive, "x"));
  EXPECT_EQ(TakePayload(plain, 0), "x");
  plain.Finish(0, false);
  EXPECT_EQ(plain.TrackedKeys(), 0u);
}

}  // namespace
}  // namespace drc::pool
