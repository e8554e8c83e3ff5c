// Tests of the Store's leases, answering claims, run claims and interrupted
// experiments, on both backends, within one process (several threads on
// one store). postgres_store_test.cc has the same between two stores on
// one PostgreSQL database (two replicas).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/store/store.h"
#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::kAlice;
using testing::kBob;
using Clock = std::chrono::steady_clock;

class StoreLeasesTest : public testing::StoreBackendTest {};

// Experiments created in a row get distinct creation milliseconds, so that
// "oldest first" has one answer.
StatusOr<ExperimentRecord> CreateAfterAMillisecond(Store& store, const std::string& owner, std::int64_t runs) {
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return store.CreateExperiment(owner, R"({"runs":)" + std::to_string(runs) + "}", runs);
}

// ---- Leases ----------------------------------------------------------------------

TEST_P(StoreLeasesTest, ASecondLeaseOfAControllerWaitsUntilTheFirstIsDestroyed) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<std::unique_ptr<ControllerLease>> first = store->LeaseController("c1", Clock::now());
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  std::atomic<bool> leased{false};
  std::thread second([&] {
    StatusOr<std::unique_ptr<ControllerLease>> lease =
        store->LeaseController("c1", Clock::now() + std::chrono::seconds(10));
    EXPECT_TRUE(lease.ok()) << lease.status().ToString();
    leased = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(leased.load()) << "the second lease did not wait for the first";
  first->reset();
  second.join();
  EXPECT_TRUE(leased.load());
}

TEST_P(StoreLeasesTest, ALeaseTimesOutWithUnavailableAtTheDeadline) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<std::unique_ptr<ControllerLease>> held = store->LeaseController("c1", Clock::now());
  ASSERT_TRUE(held.ok());
  const auto start = Clock::now();
  StatusOr<std::unique_ptr<ControllerLease>> late =
      store->LeaseController("c1", start + std::chrono::milliseconds(100));
  const auto waited = Clock::now() - start;
  ASSERT_FALSE(late.ok());
  EXPECT_EQ(late.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(late.status().message(), HasSubstr("controller c1"));
  EXPECT_GE(waited, std::chrono::milliseconds(100));
  EXPECT_LT(waited, std::chrono::seconds(5));
}

TEST_P(StoreLeasesTest, LeasesOfDifferentControllersDoNotBlockEachOther) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<std::unique_ptr<ControllerLease>> first = store->LeaseController("c1", Clock::now());
  ASSERT_TRUE(first.ok());
  // A deadline already past: only a lease free at once is taken.
  StatusOr<std::unique_ptr<ControllerLease>> other = store->LeaseController("c2", Clock::now());
  EXPECT_TRUE(other.ok()) << other.status().ToString();
  // And a released lease is free at once again.
  first->reset();
  EXPECT_TRUE(store->LeaseController("c1", Clock::now()).ok());
}

// ---- Answering claims ---------------------------------------------------------------

TEST_P(StoreLeasesTest, TheOnlyProcessAnswersEveryControllerAndKeepsAnswering) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  for (const char* id : {"c1", "c2", "c1", "no-such-controller"}) {
    StatusOr<bool> answering = store->ClaimAnswering(id);
    ASSERT_TRUE(answering.ok()) << answering.status().ToString();
    EXPECT_TRUE(*answering) << id;
  }
}

// ---- Run claims ---------------------------------------------------------------------

TEST_P(StoreLeasesTest, ClaimsGiveDistinctRunsLowestIndexFirstOfTheOldestLiveExperiment) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> done = CreateAfterAMillisecond(*store, kAlice, 2);
  StatusOr<ExperimentRecord> older = CreateAfterAMillisecond(*store, kAlice, 3);
  StatusOr<ExperimentRecord> newer = CreateAfterAMillisecond(*store, kBob, 2);
  ASSERT_TRUE(done.ok() && older.ok() && newer.ok());
  ASSERT_TRUE(store->FinishExperiment(done->id, ExperimentStatus::kDone, "{}", "").ok());
  // A run recorded already is not claimed.
  ASSERT_TRUE(store->AppendExperimentRun(older->id, 1, R"({"run":1})").ok());

  std::vector<std::unique_ptr<ExperimentRunClaim>> claims;
  for (int i = 0; i < 3; ++i) {
    StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
    ASSERT_TRUE(claim.ok()) << claim.status().ToString();
    ASSERT_NE(*claim, nullptr) << "claim " << i;
    claims.push_back(std::move(*claim));
  }
  EXPECT_EQ(claims[0]->experiment().id, older->id);
  EXPECT_EQ(claims[0]->run_index(), 0);
  EXPECT_EQ(claims[1]->experiment().id, older->id);
  EXPECT_EQ(claims[1]->run_index(), 2);
  EXPECT_EQ(claims[2]->experiment().id, newer->id);
  EXPECT_EQ(claims[2]->run_index(), 0);
  EXPECT_EQ(claims[0]->experiment().runs_total, 3);
  EXPECT_EQ(claims[0]->experiment().owner, kAlice);
}

TEST_P(StoreLeasesTest, AClaimDestroyedWithoutRecordGivesTheRunBack) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> experiment = store->CreateExperiment(kAlice, "{}", 2);
  ASSERT_TRUE(experiment.ok());
  StatusOr<std::unique_ptr<ExperimentRunClaim>> first = store->ClaimExperimentRun();
  ASSERT_TRUE(first.ok() && *first != nullptr);
  EXPECT_EQ((*first)->run_index(), 0);
  first->reset();
  StatusOr<std::unique_ptr<ExperimentRunClaim>> again = store->ClaimExperimentRun();
  ASSERT_TRUE(again.ok() && *again != nullptr);
  EXPECT_EQ((*again)->run_index(), 0);
  EXPECT_EQ(store->GetExperiment(experiment->id, kAlice)->runs_done, 0);
}

TEST_P(StoreLeasesTest, RecordStoresTheRunAndReturnsTheExperimentWithOneMoreRunDone) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> experiment = store->CreateExperiment(kAlice, "{}", 2);
  ASSERT_TRUE(experiment.ok());
  for (std::int64_t run = 0; run < 2; ++run) {
    StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
    ASSERT_TRUE(claim.ok() && *claim != nullptr);
    ASSERT_EQ((*claim)->run_index(), run);
    EXPECT_EQ((*claim)->experiment().runs_done, run);
    StatusOr<ExperimentRecord> after = (*claim)->Record(R"({"run":)" + std::to_string(run) + "}");
    ASSERT_TRUE(after.ok()) << after.status().ToString();
    EXPECT_EQ(after->runs_done, run + 1);
    EXPECT_EQ(after->status, ExperimentStatus::kRunning);
    EXPECT_EQ(after->id, experiment->id);
    EXPECT_EQ(*store->GetExperiment(experiment->id, kAlice), *after);
  }
  EXPECT_EQ(store->ExperimentRuns(experiment->id).value(),
            (std::vector<ExperimentRunRecord>{{0, R"({"run":0})"}, {1, R"({"run":1})"}}));
  // Every run recorded: nothing left to claim, and a second append of one
  // is refused as for AppendExperimentRun.
  StatusOr<std::unique_ptr<ExperimentRunClaim>> none = store->ClaimExperimentRun();
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(*none, nullptr);
  EXPECT_EQ(store->AppendExperimentRun(experiment->id, 1, "{}").status().field(), "/run_index");
}

TEST_P(StoreLeasesTest, RecordOnAnExperimentCancelledMeanwhileWritesNothing) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> experiment = store->CreateExperiment(kAlice, "{}", 3);
  ASSERT_TRUE(experiment.ok());
  StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
  ASSERT_TRUE(claim.ok() && *claim != nullptr);
  StatusOr<ExperimentRecord> cancelled = store->CancelExperiment(experiment->id, kAlice);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status().ToString();
  StatusOr<ExperimentRecord> after = (*claim)->Record(R"({"late":true})");
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_EQ(after->status, ExperimentStatus::kCancelled);
  EXPECT_EQ(after->runs_done, 0);
  EXPECT_EQ(*after, *cancelled);
  EXPECT_TRUE(store->ExperimentRuns(experiment->id).value().empty());
  claim->reset();
  StatusOr<std::unique_ptr<ExperimentRunClaim>> none = store->ClaimExperimentRun();
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(*none, nullptr);
}

TEST_P(StoreLeasesTest, NothingClaimableIsNull) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<std::unique_ptr<ExperimentRunClaim>> empty = store->ClaimExperimentRun();
  ASSERT_TRUE(empty.ok()) << empty.status().ToString();
  EXPECT_EQ(*empty, nullptr);
  ASSERT_TRUE(store->CreateExperiment(kAlice, "{}", 0).ok());
  StatusOr<ExperimentRecord> failed = store->CreateExperiment(kAlice, "{}", 2);
  ASSERT_TRUE(failed.ok());
  ASSERT_TRUE(store->FinishExperiment(failed->id, ExperimentStatus::kFailed, "", "boom").ok());
  StatusOr<std::unique_ptr<ExperimentRunClaim>> none = store->ClaimExperimentRun();
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(*none, nullptr);
}

TEST_P(StoreLeasesTest, ThreadsClaimingTogetherGetEveryRunOnce) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  constexpr int kRuns = 40;
  StatusOr<ExperimentRecord> experiment = store->CreateExperiment(kAlice, "{}", kRuns);
  ASSERT_TRUE(experiment.ok());
  std::mutex mutex;
  std::vector<std::int64_t> claimed;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      while (true) {
        StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
        if (!claim.ok()) {
          ++failures;
          return;
        }
        if (*claim == nullptr) return;
        const std::int64_t run = (*claim)->run_index();
        if (!(*claim)->Record("{}").ok()) ++failures;
        std::lock_guard<std::mutex> guard(mutex);
        claimed.push_back(run);
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  std::sort(claimed.begin(), claimed.end());
  std::vector<std::int64_t> every(kRuns);
  for (int i = 0; i < kRuns; ++i) every[i] = i;
  EXPECT_EQ(claimed, every);
  EXPECT_EQ(store->GetExperiment(experiment->id, kAlice)->runs_done, kRuns);
}

// ---- Interrupted experiments ------------------------------------------------------------

TEST_P(StoreLeasesTest, InterruptedExperimentsAreTheLiveOnesOfEveryOwnerOldestFirst) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> queued = CreateAfterAMillisecond(*store, kAlice, 2);
  StatusOr<ExperimentRecord> done = CreateAfterAMillisecond(*store, kAlice, 1);
  // Every run recorded, but nobody finished it: its runner died in between.
  StatusOr<ExperimentRecord> unfinished = CreateAfterAMillisecond(*store, kBob, 1);
  StatusOr<ExperimentRecord> cancelled = CreateAfterAMillisecond(*store, kBob, 1);
  ASSERT_TRUE(queued.ok() && done.ok() && unfinished.ok() && cancelled.ok());
  ASSERT_TRUE(store->FinishExperiment(done->id, ExperimentStatus::kDone, "{}", "").ok());
  ASSERT_TRUE(store->AppendExperimentRun(unfinished->id, 0, "{}").ok());
  ASSERT_TRUE(store->CancelExperiment(cancelled->id, kBob).ok());

  Reopen(store);
  ASSERT_NE(store, nullptr);
  StatusOr<std::vector<ExperimentRecord>> interrupted = store->InterruptedExperiments();
  ASSERT_TRUE(interrupted.ok()) << interrupted.status().ToString();
  std::vector<std::string> ids;
  for (const ExperimentRecord& record : *interrupted) ids.push_back(record.id);
  EXPECT_THAT(ids, ElementsAre(queued->id, unfinished->id));
  ASSERT_EQ(interrupted->size(), 2u);
  EXPECT_EQ((*interrupted)[1].runs_done, 1);
  EXPECT_EQ((*interrupted)[1].status, ExperimentStatus::kRunning);
  // Nothing is marked by asking.
  EXPECT_EQ(store->GetExperiment(queued->id, kAlice)->status, ExperimentStatus::kQueued);
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreLeasesTest, testing::kEveryBackend, testing::BackendName);

}  // namespace
}  // namespace drc::store
