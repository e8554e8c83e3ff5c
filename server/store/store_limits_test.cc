// Tests of what the Store does at its limits: the data dir lock against file
// operations, a full database (SQLite files in temporary data dirs), and,
// on both backends, the per-owner quotas and the keyed answers of
// idempotent steps.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/store/sqlite_handle.h"
#include "server/store/sqlite_store.h"
#include "server/store/store.h"
#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::HasSubstr;
using testing::Bits;
using testing::kAlice;
using testing::kBob;
using testing::OpenOrDie;
using testing::RawExecute;
using testing::RawQuery;
using testing::TempDir;

class StoreLimitsBackendTest : public testing::StoreBackendTest {};

// A controller with `values` scenario values (one column), each distinct so
// that a lost or mixed-up write shows in the bits.
ControllerRecord ControllerOf(const std::string& owner, int values) {
  ControllerRecord record;
  record.owner = owner;
  record.spec_json = R"({"horizon":3})";
  record.scenario_rows = values;
  record.scenario_cols = values > 0 ? 1 : 0;
  for (int i = 0; i < values; ++i) record.scenarios.push_back(1.0 / (i + 3.0));
  record.state.nominal = {1.0, -2.0};
  return record;
}

ControllerStateRecord StateAt(std::int64_t step) {
  ControllerStateRecord state;
  state.step = step;
  state.nominal = {0.5 * static_cast<double>(step), -1.0};
  state.has_plan = true;
  state.plan = {static_cast<double>(step), 0.25};
  return state;
}

// ---- The data dir lock --------------------------------------------------------------

TEST(StoreLimitsTest, DeletingOrReplacingTheLockFileDoesNotLetASecondStoreIn) {
  TempDir dir;
  std::unique_ptr<Store> first = OpenOrDie(dir.path());
  ASSERT_NE(first, nullptr);
  const std::string lock_file = dir.path() + "/drcd.lock";
  ASSERT_EQ(::unlink(lock_file.c_str()), 0);
  StatusOr<std::unique_ptr<SqliteStore>> second = SqliteStore::Open(dir.path());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(second.status().message(), HasSubstr("in use by another store"));

  // A fresh file under the old name is no way in either.
  std::ofstream(lock_file) << "";
  second = SqliteStore::Open(dir.path());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kUnavailable);

  // The first store still writes, and once it is closed the dir opens again.
  ASSERT_TRUE(first->CreateController(ControllerOf(kAlice, 2)).ok());
  first.reset();
  std::unique_ptr<Store> reopened = OpenOrDie(dir.path());
  ASSERT_NE(reopened, nullptr);
  EXPECT_EQ(*reopened->CountControllers(kAlice), 1);
}

// ---- A full database ----------------------------------------------------------------

// max_page_count stands in for a full disk: SQLite answers a write past it
// with SQLITE_FULL, the code it gives for ENOSPC, through the same pager
// path, deterministically and without root (tests/drcd_store_test.sh fills
// a real tmpfs).
TEST(StoreLimitsTest, AFullDatabaseIsInsufficientStorageAndLosesNothingAcknowledged) {
  TempDir dir;
  std::vector<ControllerRecord> acknowledged;
  Status full;
  {
    std::unique_ptr<Store> store = OpenOrDie(dir.path(), StoreOptions{256 * 1024});
    ASSERT_NE(store, nullptr);
    // 2,000 doubles = 16 kB per controller: the limit is reached within 16.
    for (int i = 0; i < 64; ++i) {
      StatusOr<ControllerRecord> created = store->CreateController(ControllerOf(kAlice, 2000 + i));
      if (!created.ok()) {
        full = created.status();
        break;
      }
      acknowledged.push_back(*created);
    }
    ASSERT_FALSE(full.ok()) << "the database never filled";
    EXPECT_EQ(full.code(), StatusCode::kInsufficientStorage) << full.ToString();
    EXPECT_THAT(full.message(), HasSubstr("full"));
    ASSERT_GE(acknowledged.size(), 2u);
    // Nothing of the failed create is stored, and reads go on.
    EXPECT_EQ(*store->CountControllers(kAlice), static_cast<std::int64_t>(acknowledged.size()));

    // A keyed step whose answer does not fit: neither state nor answer.
    const ControllerRecord& first = acknowledged.front();
    const StoredAnswer big{"key-1", "digest", std::string(300 * 1024, 'a')};
    StatusOr<std::int64_t> step = store->UpdateControllerState(first.id, kAlice, 1, StateAt(1), &big);
    ASSERT_FALSE(step.ok());
    EXPECT_EQ(step.status().code(), StatusCode::kInsufficientStorage) << step.status().ToString();
    StatusOr<ControllerRecord> unchanged = store->GetController(first.id, kAlice);
    ASSERT_TRUE(unchanged.ok());
    EXPECT_EQ(unchanged->state, first.state);
    EXPECT_FALSE(store->FindAnswer(first.id, kAlice, "key-1")->has_value());

    // Freeing room (a delete) makes writes work again on the same store.
    ASSERT_TRUE(store->DeleteController(acknowledged.back().id, kAlice).ok());
    acknowledged.pop_back();
    StatusOr<std::int64_t> after = store->UpdateControllerState(first.id, kAlice, 1, StateAt(1));
    ASSERT_TRUE(after.ok()) << after.status().ToString();
    acknowledged.front().state = StateAt(1);
    acknowledged.front().state.revision = *after;
  }
  // Reopened without the limit: every acknowledged write, bit-exact.
  std::unique_ptr<Store> reopened = OpenOrDie(dir.path());
  ASSERT_NE(reopened, nullptr);
  EXPECT_EQ(*reopened->CountControllers(kAlice), static_cast<std::int64_t>(acknowledged.size()));
  for (const ControllerRecord& expected : acknowledged) {
    StatusOr<ControllerRecord> stored = reopened->GetController(expected.id, kAlice);
    ASSERT_TRUE(stored.ok()) << stored.status().ToString();
    EXPECT_EQ(Bits(stored->scenarios), Bits(expected.scenarios));
    EXPECT_EQ(stored->state, expected.state);
  }
  EXPECT_TRUE(reopened->CreateController(ControllerOf(kAlice, 2000)).ok());
}

// What each SQLite failure becomes: a full disk (also when it surfaces as a
// write, sync or WAL-index I/O error) is 507 material, a passing condition
// 503, corruption 500.
TEST(StoreLimitsTest, SqliteFailuresMapToTheServersKindOfFailure) {
  const std::pair<int, StatusCode> cases[] = {
      {SQLITE_FULL, StatusCode::kInsufficientStorage},         {SQLITE_IOERR_WRITE, StatusCode::kInsufficientStorage},
      {SQLITE_IOERR_FSYNC, StatusCode::kInsufficientStorage},  {SQLITE_IOERR_SHMSIZE, StatusCode::kInsufficientStorage},
      {SQLITE_IOERR_READ, StatusCode::kUnavailable},           {SQLITE_IOERR_LOCK, StatusCode::kUnavailable},
      {SQLITE_BUSY, StatusCode::kUnavailable},                 {SQLITE_NOMEM, StatusCode::kUnavailable},
      {SQLITE_CANTOPEN, StatusCode::kUnavailable},             {SQLITE_READONLY, StatusCode::kUnavailable},
      {SQLITE_CORRUPT, StatusCode::kInternal},                 {SQLITE_NOTADB, StatusCode::kInternal},
      {SQLITE_CONSTRAINT_PRIMARYKEY, StatusCode::kInternal},
  };
  for (const auto& [code, expected] : cases) {
    const Status status = SqliteStatus(code, "write", "detail");
    EXPECT_EQ(status.code(), expected) << "sqlite code " << code << ": " << status.ToString();
    EXPECT_THAT(status.message(), HasSubstr("sqlite code " + std::to_string(code)));
  }
}

TEST(StoreLimitsTest, ANegativeDatabaseLimitIsInvalid) {
  TempDir dir;
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path(), StoreOptions{-1});
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInvalidArgument);
}

// ---- Quotas -------------------------------------------------------------------------

TEST_P(StoreLimitsBackendTest, TheControllerQuotaIsPerOwnerAndFreedByADelete) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> first = store->CreateController(ControllerOf(kAlice, 1), 2);
  ASSERT_TRUE(first.ok());
  ASSERT_TRUE(store->CreateController(ControllerOf(kAlice, 1), 2).ok());
  StatusOr<ControllerRecord> third = store->CreateController(ControllerOf(kAlice, 1), 2);
  ASSERT_FALSE(third.ok());
  EXPECT_EQ(third.status().code(), StatusCode::kQuotaExceeded);
  EXPECT_THAT(third.status().message(), HasSubstr("2 controllers"));
  EXPECT_EQ(*store->CountControllers(kAlice), 2);
  // Another owner has a quota of its own; no limit (0) is no limit.
  EXPECT_TRUE(store->CreateController(ControllerOf(kBob, 1), 2).ok());
  EXPECT_TRUE(store->CreateController(ControllerOf(kAlice, 1), 0).ok());
  EXPECT_EQ(*store->CountControllers(kAlice), 3);
  ASSERT_TRUE(store->DeleteController(first->id, kAlice).ok());
  EXPECT_FALSE(store->CreateController(ControllerOf(kAlice, 1), 2).ok());
  EXPECT_TRUE(store->CreateController(ControllerOf(kAlice, 1), 3).ok());
}

TEST_P(StoreLimitsBackendTest, TheRunQuotaCountsTheUnfinishedRunsOfLiveExperiments) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  // One experiment larger than the whole quota can never be accepted: 422.
  StatusOr<ExperimentRecord> huge = store->CreateExperiment(kAlice, "{}", 11, 10);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(huge.status().field(), "/runs");

  StatusOr<ExperimentRecord> six = store->CreateExperiment(kAlice, "{}", 6, 10);
  ASSERT_TRUE(six.ok());
  StatusOr<ExperimentRecord> five = store->CreateExperiment(kAlice, "{}", 5, 10);
  ASSERT_FALSE(five.ok());
  EXPECT_EQ(five.status().code(), StatusCode::kQuotaExceeded);
  EXPECT_EQ(five.status().field(), "/runs");
  EXPECT_THAT(five.status().message(), HasSubstr("6 queued"));
  EXPECT_TRUE(store->CreateExperiment(kBob, "{}", 10, 10).ok());

  // Two finished runs free two places: 4 left queued, 6 more fit.
  ASSERT_TRUE(store->AppendExperimentRun(six->id, 0, "{}").ok());
  ASSERT_TRUE(store->AppendExperimentRun(six->id, 1, "{}").ok());
  EXPECT_EQ(*store->QueuedExperimentRuns(kAlice), 4);
  StatusOr<ExperimentRecord> more = store->CreateExperiment(kAlice, "{}", 6, 10);
  ASSERT_TRUE(more.ok()) << more.status().ToString();
  EXPECT_EQ(*store->QueuedExperimentRuns(kAlice), 10);
  // A cancelled experiment's runs are no longer queued.
  ASSERT_TRUE(store->CancelExperiment(six->id, kAlice).ok());
  EXPECT_EQ(*store->QueuedExperimentRuns(kAlice), 6);
  EXPECT_TRUE(store->CreateExperiment(kAlice, "{}", 4, 10).ok());
}

// ---- Keyed answers ------------------------------------------------------------------

TEST_P(StoreLimitsBackendTest, AKeyedAnswerIsStoredWithItsStateAndSurvivesAReopen) {
  std::string id;
  const StoredAnswer answer{"step-0001", "digest-a", R"({"step":0,"u":[0.125]})"};
  {
    std::unique_ptr<Store> store = Open();
    ASSERT_NE(store, nullptr);
    StatusOr<ControllerRecord> created = store->CreateController(ControllerOf(kAlice, 1));
    ASSERT_TRUE(created.ok());
    id = created->id;
    EXPECT_FALSE(store->FindAnswer(id, kAlice, answer.key)->has_value());
    ASSERT_TRUE(store->UpdateControllerState(id, kAlice, 1, StateAt(1), &answer).ok());
    // A lost compare-and-swap stores no answer.
    const StoredAnswer late{"step-late", "digest-b", "{}"};
    StatusOr<std::int64_t> conflict = store->UpdateControllerState(id, kAlice, 1, StateAt(2), &late);
    ASSERT_FALSE(conflict.ok());
    EXPECT_EQ(conflict.status().code(), StatusCode::kAborted);
    EXPECT_FALSE(store->FindAnswer(id, kAlice, late.key)->has_value());
    // Storing the same key twice breaks the caller's promise to look first.
    EXPECT_EQ(store->UpdateControllerState(id, kAlice, 2, StateAt(2), &answer).status().code(),
              StatusCode::kInternal);
    EXPECT_EQ(store->GetController(id, kAlice)->state.revision, 2);
  }
  std::unique_ptr<Store> reopened = Open();
  ASSERT_NE(reopened, nullptr);
  StatusOr<std::optional<StoredAnswer>> found = reopened->FindAnswer(id, kAlice, answer.key);
  ASSERT_TRUE(found.ok());
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ(**found, answer);
  // Another owner's controller is not found, answer or not.
  EXPECT_EQ(reopened->FindAnswer(id, kBob, answer.key).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(reopened->FindAnswer("no-such-id", kAlice, answer.key).status().code(), StatusCode::kNotFound);
}

TEST_P(StoreLimitsBackendTest, OnlyTheNewestAnswersOfAControllerAreKeptAndADeleteDropsThem) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> mine = store->CreateController(ControllerOf(kAlice, 1));
  StatusOr<ControllerRecord> other = store->CreateController(ControllerOf(kAlice, 1));
  ASSERT_TRUE(mine.ok() && other.ok());
  const StoredAnswer other_answer{"k0", "d", "{}"};
  ASSERT_TRUE(store->UpdateControllerState(other->id, kAlice, 1, StateAt(1), &other_answer).ok());
  const std::int64_t keyed = Store::kAnswersKeptPerController + 3;
  std::int64_t revision = 1;
  for (std::int64_t k = 0; k < keyed; ++k) {
    // Unkeyed steps in between must not count against the keys kept.
    revision = *store->UpdateControllerState(mine->id, kAlice, revision, StateAt(2 * k + 1));
    const StoredAnswer answer{"k" + std::to_string(k), "d", "{\"step\":" + std::to_string(k) + "}"};
    StatusOr<std::int64_t> next = store->UpdateControllerState(mine->id, kAlice, revision, StateAt(2 * k + 2), &answer);
    ASSERT_TRUE(next.ok()) << next.status().ToString();
    revision = *next;
  }
  for (std::int64_t k = 0; k < keyed; ++k) {
    const bool kept = k >= keyed - Store::kAnswersKeptPerController;
    EXPECT_EQ(store->FindAnswer(mine->id, kAlice, "k" + std::to_string(k))->has_value(), kept) << "key k" << k;
  }
  EXPECT_EQ(QueryBehindTheStore("SELECT count(*) FROM controller_answers WHERE controller_id = '" + mine->id + "'"),
            std::to_string(Store::kAnswersKeptPerController));
  // The other controller's only key is untouched by this one's pruning.
  EXPECT_TRUE(store->FindAnswer(other->id, kAlice, "k0")->has_value());
  ASSERT_TRUE(store->DeleteController(mine->id, kAlice).ok());
  EXPECT_EQ(QueryBehindTheStore("SELECT count(*) FROM controller_answers WHERE controller_id = '" + mine->id + "'"),
            "0");
}

TEST(StoreLimitsTest, AVersionOneStoreIsMigratedKeepingItsControllers) {
  TempDir dir;
  std::string id;
  {
    std::unique_ptr<Store> store = OpenOrDie(dir.path());
    ASSERT_NE(store, nullptr);
    id = store->CreateController(ControllerOf(kAlice, 3))->id;
  }
  const std::string file = dir.path() + "/" + SqliteStore::kDatabaseFileName;
  // Undone newest first: the adaptation column of version 3, then the
  // answers table of version 2.
  RawExecute(file,
             "ALTER TABLE controller_states DROP COLUMN adaptation; DROP TABLE controller_answers; "
             "UPDATE schema_version SET version = 1;");
  std::unique_ptr<Store> store = OpenOrDie(dir.path());
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(RawQuery(file, "SELECT version FROM schema_version"), "3");
  EXPECT_TRUE(store->GetController(id, kAlice).ok());
  const StoredAnswer answer{"k", "d", "{}"};
  EXPECT_TRUE(store->UpdateControllerState(id, kAlice, 1, StateAt(1), &answer).ok());
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreLimitsBackendTest, testing::kEveryBackend, testing::BackendName);

}  // namespace
}  // namespace drc::store
