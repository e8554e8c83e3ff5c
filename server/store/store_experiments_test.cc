// Tests of the Store's experiments and their runs, on both backends (a SQLite
// file in a temporary data dir, a fresh PostgreSQL database).
#include "server/store/store.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::SizeIs;
using testing::kAlice;
using testing::kBob;

class StoreExperimentsTest : public testing::StoreBackendTest {};

// ---- Experiments -------------------------------------------------------------------

TEST_P(StoreExperimentsTest, AnExperimentGoesFromQueuedThroughRunsToDone) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> created = store->CreateExperiment(kAlice, R"({"runs":3,"steps":20})", 3);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_EQ(created->status, ExperimentStatus::kQueued);
  EXPECT_EQ(created->runs_done, 0);
  EXPECT_EQ(created->runs_total, 3);
  const std::string& id = created->id;

  StatusOr<ExperimentRecord> progress = store->UpdateExperimentProgress(id, R"({"partial":true})");
  ASSERT_TRUE(progress.ok()) << progress.status().ToString();
  EXPECT_EQ(progress->status, ExperimentStatus::kRunning);
  EXPECT_EQ(progress->result_json, R"({"partial":true})");

  StatusOr<ExperimentRecord> after_run = store->AppendExperimentRun(id, 2, R"({"run":2})");
  ASSERT_TRUE(after_run.ok()) << after_run.status().ToString();
  EXPECT_EQ(after_run->runs_done, 1);
  after_run = store->AppendExperimentRun(id, 0, R"({"run":0})");
  ASSERT_TRUE(after_run.ok());
  EXPECT_EQ(after_run->runs_done, 2);

  StatusOr<ExperimentRecord> duplicate = store->AppendExperimentRun(id, 2, R"({"run":"again"})");
  ASSERT_FALSE(duplicate.ok());
  EXPECT_EQ(duplicate.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(duplicate.status().field(), "/run_index");
  EXPECT_EQ(store->AppendExperimentRun(id, 3, "{}").status().field(), "/run_index");
  EXPECT_EQ(store->AppendExperimentRun(id, -1, "{}").status().field(), "/run_index");

  StatusOr<std::vector<ExperimentRunRecord>> runs = store->ExperimentRuns(id);
  ASSERT_TRUE(runs.ok());
  EXPECT_EQ(*runs, (std::vector<ExperimentRunRecord>{{0, R"({"run":0})"}, {2, R"({"run":2})"}}));

  EXPECT_EQ(store->FinishExperiment(id, ExperimentStatus::kRunning, "", "").status().field(), "/status");
  StatusOr<ExperimentRecord> done = store->FinishExperiment(id, ExperimentStatus::kDone, R"({"mean":0.5})", "");
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->status, ExperimentStatus::kDone);
  EXPECT_EQ(done->result_json, R"({"mean":0.5})");
  EXPECT_EQ(done->runs_done, 2);
  EXPECT_GE(done->updated_unix_ms, done->created_unix_ms);

  // Terminal is sticky: later writes change nothing and say so.
  StatusOr<ExperimentRecord> late_run = store->AppendExperimentRun(id, 1, R"({"run":1})");
  ASSERT_TRUE(late_run.ok());
  EXPECT_EQ(*late_run, *done);
  StatusOr<ExperimentRecord> late_fail = store->FinishExperiment(id, ExperimentStatus::kFailed, "", "boom");
  ASSERT_TRUE(late_fail.ok());
  EXPECT_EQ(*late_fail, *done);
  StatusOr<ExperimentRecord> late_progress = store->UpdateExperimentProgress(id, "{}");
  ASSERT_TRUE(late_progress.ok());
  EXPECT_EQ(*late_progress, *done);
  EXPECT_THAT(store->ExperimentRuns(id).value(), SizeIs(2));

  StatusOr<ExperimentRecord> read = store->GetExperiment(id, kAlice);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(*read, *done);
}

TEST_P(StoreExperimentsTest, AFailedExperimentKeepsItsError) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> created = store->CreateExperiment(kAlice, "{}", 1);
  ASSERT_TRUE(created.ok());
  StatusOr<ExperimentRecord> failed =
      store->FinishExperiment(created->id, ExperimentStatus::kFailed, "", "worker died twice");
  ASSERT_TRUE(failed.ok());
  EXPECT_EQ(failed->status, ExperimentStatus::kFailed);
  EXPECT_EQ(failed->error, "worker died twice");
}

TEST_P(StoreExperimentsTest, CancelIsByOwnerAndKeepsThePartialResult) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ExperimentRecord> created = store->CreateExperiment(kAlice, "{}", 4);
  ASSERT_TRUE(created.ok());
  const std::string& id = created->id;
  ASSERT_TRUE(store->AppendExperimentRun(id, 0, R"({"run":0})").ok());
  ASSERT_TRUE(store->UpdateExperimentProgress(id, R"({"partial":1})").ok());

  EXPECT_EQ(store->CancelExperiment(id, kBob).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->GetExperiment(id, kBob).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->GetExperiment(id, kAlice)->status, ExperimentStatus::kRunning);

  StatusOr<ExperimentRecord> cancelled = store->CancelExperiment(id, kAlice);
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->status, ExperimentStatus::kCancelled);
  EXPECT_EQ(cancelled->result_json, R"({"partial":1})");
  EXPECT_EQ(cancelled->runs_done, 1);

  // The runner finishing afterwards learns that the cancel won.
  StatusOr<ExperimentRecord> finished = store->FinishExperiment(id, ExperimentStatus::kDone, "{}", "");
  ASSERT_TRUE(finished.ok());
  EXPECT_EQ(finished->status, ExperimentStatus::kCancelled);
}

TEST_P(StoreExperimentsTest, ExperimentsAreListedByOwnerAndUnknownIdsAreNotFound) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateExperiment(kAlice, "{}", 1).ok());
  ASSERT_TRUE(store->CreateExperiment(kAlice, "{}", 2).ok());
  ASSERT_TRUE(store->CreateExperiment(kBob, "{}", 3).ok());
  EXPECT_THAT(store->ListExperiments(kAlice).value(), SizeIs(2));
  EXPECT_THAT(store->ListExperiments(kBob).value(), SizeIs(1));
  EXPECT_THAT(store->ListExperiments("nobody").value(), SizeIs(0));
  const std::string unknown(32, 'f');
  EXPECT_EQ(store->GetExperiment(unknown, kAlice).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->ExperimentRuns(unknown).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->AppendExperimentRun(unknown, 0, "{}").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->UpdateExperimentProgress(unknown, "{}").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->FinishExperiment(unknown, ExperimentStatus::kDone, "", "").status().code(),
            StatusCode::kNotFound);
  EXPECT_EQ(store->CreateExperiment(kAlice, "{}", -1).status().field(), "/runs");
}

TEST_P(StoreExperimentsTest, LiveExperimentsAreReportedAfterARestart) {
  std::string queued_id;
  std::string running_id;
  {
    std::unique_ptr<Store> store = Open();
    ASSERT_NE(store, nullptr);
    StatusOr<ExperimentRecord> queued = store->CreateExperiment(kAlice, "{}", 2);
    StatusOr<ExperimentRecord> running = store->CreateExperiment(kBob, "{}", 2);
    StatusOr<ExperimentRecord> done = store->CreateExperiment(kAlice, "{}", 1);
    ASSERT_TRUE(queued.ok() && running.ok() && done.ok());
    queued_id = queued->id;
    running_id = running->id;
    ASSERT_TRUE(store->AppendExperimentRun(running_id, 1, R"({"run":1})").ok());
    ASSERT_TRUE(store->FinishExperiment(done->id, ExperimentStatus::kDone, "{}", "").ok());
  }
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<std::vector<ExperimentRecord>> interrupted = store->InterruptedExperiments();
  ASSERT_TRUE(interrupted.ok()) << interrupted.status().ToString();
  ASSERT_THAT(*interrupted, SizeIs(2));
  std::vector<std::string> ids = {(*interrupted)[0].id, (*interrupted)[1].id};
  EXPECT_THAT(ids, ::testing::UnorderedElementsAre(queued_id, running_id));
  // The resumed runner skips the run already recorded.
  StatusOr<std::vector<ExperimentRunRecord>> runs = store->ExperimentRuns(running_id);
  ASSERT_TRUE(runs.ok());
  EXPECT_EQ(*runs, (std::vector<ExperimentRunRecord>{{1, R"({"run":1})"}}));
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreExperimentsTest, testing::kEveryBackend, testing::BackendName);

}  // namespace
}  // namespace drc::store
