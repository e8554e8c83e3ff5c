// Tests of the Store's controllers and their states, on both backends (a SQLite
// file in a temporary data dir, a fresh PostgreSQL database); the tests that
// damage the SQLite file behind the store's back are SQLite's alone.
#include "server/store/store.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::HasSubstr;
using ::testing::SizeIs;
using testing::Bits;
using testing::kAlice;
using testing::kBob;
using testing::OpenOrDie;
using testing::RawExecute;
using testing::TempDir;

std::string DatabaseFile(const TempDir& dir) { return dir.path() + "/" + SqliteStore::kDatabaseFileName; }

class StoreControllersTest : public testing::StoreBackendTest {};

// A controller whose doubles exercise the bit patterns a text format would
// lose: signed zero, subnormals, the extremes, and a non-terminating binary
// fraction.
ControllerRecord SampleController(const std::string& owner) {
  ControllerRecord record;
  record.owner = owner;
  record.spec_json = R"({"horizon":10,"name":"caf\u00e9 \u2713","seed":1})";
  record.scenario_rows = 3;
  record.scenario_cols = 2;
  record.scenarios = {0.1, -0.0, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(),
                      std::numeric_limits<double>::lowest(), 1.0 / 3.0};
  record.state.step = 0;
  record.state.nominal = {1.0, -2.5};
  record.state.has_plan = false;
  return record;
}

ControllerStateRecord StateAfter(std::int64_t step) {
  ControllerStateRecord state;
  state.step = step;
  state.nominal = {0.1 * static_cast<double>(step), -1.0 / static_cast<double>(step + 1)};
  state.has_plan = true;
  state.plan = {std::sqrt(2.0), -0.0, static_cast<double>(step)};
  state.adaptation = {0.1 * static_cast<double>(step), -0.0, std::numeric_limits<double>::denorm_min()};
  return state;
}

// An adaptation window whose doubles a text format would lose (as in
// SampleController's scenarios).
std::vector<double> SampleAdaptation() {
  return {0.1, std::numeric_limits<double>::denorm_min(), -0.0, 1.0 / 3.0, std::numeric_limits<double>::lowest()};
}

void ExpectSameController(const ControllerRecord& actual, const ControllerRecord& expected) {
  EXPECT_EQ(actual.id, expected.id);
  EXPECT_EQ(actual.owner, expected.owner);
  EXPECT_EQ(actual.spec_json, expected.spec_json);
  EXPECT_EQ(actual.scenario_rows, expected.scenario_rows);
  EXPECT_EQ(actual.scenario_cols, expected.scenario_cols);
  EXPECT_EQ(Bits(actual.scenarios), Bits(expected.scenarios));
  EXPECT_EQ(actual.created_unix_ms, expected.created_unix_ms);
  EXPECT_EQ(actual.state.step, expected.state.step);
  EXPECT_EQ(Bits(actual.state.nominal), Bits(expected.state.nominal));
  EXPECT_EQ(actual.state.has_plan, expected.state.has_plan);
  EXPECT_EQ(Bits(actual.state.plan), Bits(expected.state.plan));
  EXPECT_EQ(Bits(actual.state.adaptation), Bits(expected.state.adaptation));
  EXPECT_EQ(actual.state.revision, expected.state.revision);
}

// ---- Controllers ---------------------------------------------------------------

TEST_P(StoreControllersTest, ACreatedControllerReadsBackBitExact) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ControllerRecord draft = SampleController(kAlice);
  draft.id = "ignored";
  draft.state.revision = 77;
  StatusOr<ControllerRecord> created = store->CreateController(draft);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_THAT(created->id, SizeIs(32));
  EXPECT_EQ(created->id.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(created->state.revision, 1);
  EXPECT_GT(created->created_unix_ms, 1'600'000'000'000);

  StatusOr<ControllerRecord> read = store->GetController(created->id, kAlice);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectSameController(*read, *created);
  EXPECT_EQ(Bits(read->scenarios), Bits(draft.scenarios));
  EXPECT_EQ(read->spec_json, draft.spec_json);
  // The state alone reads back as the whole record has it.
  StatusOr<ControllerStateRecord> state = store->GetControllerState(created->id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_EQ(state->revision, 1);
  EXPECT_EQ(state->step, read->state.step);
  EXPECT_EQ(state->has_plan, read->state.has_plan);
  EXPECT_EQ(Bits(state->nominal), Bits(draft.state.nominal));
  EXPECT_EQ(Bits(state->plan), Bits(draft.state.plan));
}

TEST_P(StoreControllersTest, AnEmptyPlanIsNotNoPlan) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ControllerRecord draft = SampleController(kAlice);
  draft.scenario_rows = 0;
  draft.scenarios.clear();
  draft.state.nominal.clear();
  draft.state.has_plan = true;
  StatusOr<ControllerRecord> created = store->CreateController(draft);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  StatusOr<ControllerRecord> read = store->GetController(created->id, kAlice);
  ASSERT_TRUE(read.ok());
  EXPECT_TRUE(read->state.has_plan);
  EXPECT_TRUE(read->state.plan.empty());
  EXPECT_TRUE(read->scenarios.empty());
  EXPECT_TRUE(read->state.nominal.empty());
}

TEST_P(StoreControllersTest, NonFiniteValuesAreRefusedWithTheirField) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  ControllerRecord bad_scenarios = SampleController(kAlice);
  bad_scenarios.scenarios[4] = inf;
  StatusOr<ControllerRecord> created = store->CreateController(bad_scenarios);
  ASSERT_FALSE(created.ok());
  EXPECT_EQ(created.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(created.status().field(), "/scenarios/4");

  ControllerRecord bad_nominal = SampleController(kAlice);
  bad_nominal.state.nominal[1] = nan;
  EXPECT_EQ(store->CreateController(bad_nominal).status().field(), "/state/nominal/1");

  StatusOr<ControllerRecord> good = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(good.ok());
  ControllerStateRecord bad_plan = StateAfter(1);
  bad_plan.plan[2] = -inf;
  StatusOr<std::int64_t> updated = store->UpdateControllerState(good->id, kAlice, 1, bad_plan);
  ASSERT_FALSE(updated.ok());
  EXPECT_EQ(updated.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(updated.status().field(), "/plan/2");

  // Nothing was written by the refused update.
  StatusOr<ControllerRecord> read = store->GetController(good->id, kAlice);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->state.revision, 1);
  EXPECT_EQ(*store->CountAllControllers(), 1);
}

TEST_P(StoreControllersTest, InconsistentShapesAreRefused) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ControllerRecord wrong_shape = SampleController(kAlice);
  wrong_shape.scenario_cols = 4;
  EXPECT_EQ(store->CreateController(wrong_shape).status().field(), "/scenarios");
  ControllerRecord negative = SampleController(kAlice);
  negative.scenario_rows = -3;
  negative.scenario_cols = -2;
  EXPECT_EQ(store->CreateController(negative).status().field(), "/scenarios");
  ControllerRecord plan_without_flag = SampleController(kAlice);
  plan_without_flag.state.plan = {1.0};
  EXPECT_EQ(store->CreateController(plan_without_flag).status().field(), "/state/plan");
  ControllerRecord negative_step = SampleController(kAlice);
  negative_step.state.step = -1;
  EXPECT_EQ(store->CreateController(negative_step).status().field(), "/state/step");
}

TEST_P(StoreControllersTest, AnotherOwnersControllerLooksExactlyLikeAMissingOne) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(created.ok());
  const std::string& id = created->id;

  StatusOr<ControllerRecord> as_bob = store->GetController(id, kBob);
  ASSERT_FALSE(as_bob.ok());
  EXPECT_EQ(as_bob.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->GetControllerState(id, kBob).status().message(), as_bob.status().message());
  EXPECT_EQ(store->UpdateControllerState(id, kBob, 1, StateAfter(1)).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->DeleteController(id, kBob).code(), StatusCode::kNotFound);
  EXPECT_THAT(store->ListControllers(kBob).value(), SizeIs(0));

  // Bob's attempts changed nothing.
  StatusOr<ControllerRecord> as_alice = store->GetController(id, kAlice);
  ASSERT_TRUE(as_alice.ok());
  EXPECT_EQ(as_alice->state.revision, 1);

  // The DDS transport looks the owner up by id alone.
  StatusOr<std::string> owner = store->ControllerOwner(id);
  ASSERT_TRUE(owner.ok());
  EXPECT_EQ(*owner, kAlice);

  ASSERT_TRUE(store->DeleteController(id, kAlice).ok());
  EXPECT_EQ(store->ControllerOwner(id).status().code(), StatusCode::kNotFound);
  StatusOr<ControllerRecord> missing = store->GetController(id, kAlice);
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(missing.status().message(), as_bob.status().message());
}

TEST_P(StoreControllersTest, ListingShowsOnlyTheOwnersControllersOldestFirst) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  std::vector<std::string> alice_ids;
  for (int i = 0; i < 3; ++i) {
    StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
    ASSERT_TRUE(created.ok());
    alice_ids.push_back(created->id);
    ASSERT_TRUE(store->CreateController(SampleController(kBob)).ok());
  }
  ASSERT_TRUE(store->UpdateControllerState(alice_ids[1], kAlice, 1, StateAfter(1)).ok());

  StatusOr<std::vector<ControllerSummary>> listed = store->ListControllers(kAlice);
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  ASSERT_THAT(*listed, SizeIs(3));
  // Equal millisecond timestamps are ordered by id, so compare as sets.
  std::vector<std::string> listed_ids;
  for (const ControllerSummary& summary : *listed) {
    listed_ids.push_back(summary.id);
    EXPECT_EQ(summary.scenario_rows, 3);
    EXPECT_EQ(summary.scenario_cols, 2);
    EXPECT_EQ(summary.revision, summary.id == alice_ids[1] ? 2 : 1);
    EXPECT_EQ(summary.step, summary.id == alice_ids[1] ? 1 : 0);
  }
  EXPECT_THAT(listed_ids, ::testing::UnorderedElementsAreArray(alice_ids));
  for (std::size_t i = 1; i < listed->size(); ++i) {
    EXPECT_LE((*listed)[i - 1].created_unix_ms, (*listed)[i].created_unix_ms);
  }

  StatusOr<std::int64_t> all = store->CountAllControllers();
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  EXPECT_EQ(*all, 6);
}

TEST_P(StoreControllersTest, StateWritesAreCompareAndSwapOnTheRevision) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(created.ok());
  const std::string& id = created->id;

  StatusOr<std::int64_t> second = store->UpdateControllerState(id, kAlice, 1, StateAfter(1));
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(*second, 2);

  // A step computed from revision 1 arriving after revision 2 was written.
  StatusOr<std::int64_t> stale = store->UpdateControllerState(id, kAlice, 1, StateAfter(7));
  ASSERT_FALSE(stale.ok());
  EXPECT_EQ(stale.status().code(), StatusCode::kAborted);
  EXPECT_THAT(stale.status().message(), HasSubstr("revision conflict"));

  StatusOr<ControllerRecord> read = store->GetController(id, kAlice);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->state.revision, 2);
  ControllerStateRecord expected = StateAfter(1);
  expected.revision = 2;
  EXPECT_EQ(read->state.step, expected.step);
  EXPECT_EQ(Bits(read->state.nominal), Bits(expected.nominal));
  EXPECT_EQ(Bits(read->state.plan), Bits(expected.plan));

  // A reset: no plan any more, step 0, the scenarios untouched.
  ControllerStateRecord reset;
  reset.nominal = {4.0, 5.0};
  StatusOr<std::int64_t> third = store->UpdateControllerState(id, kAlice, 2, reset);
  ASSERT_TRUE(third.ok());
  read = store->GetController(id, kAlice);
  ASSERT_TRUE(read.ok());
  EXPECT_FALSE(read->state.has_plan);
  EXPECT_TRUE(read->state.plan.empty());
  EXPECT_EQ(read->state.step, 0);
  EXPECT_EQ(read->state.revision, 3);
  EXPECT_EQ(Bits(read->scenarios), Bits(created->scenarios));
}

// ---- Adaptation ------------------------------------------------------------------

TEST_P(StoreControllersTest, AnAdaptationReadsBackBitExactAlsoAfterReopening) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ControllerRecord draft = SampleController(kAlice);
  draft.state.adaptation = SampleAdaptation();
  StatusOr<ControllerRecord> created = store->CreateController(draft);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_EQ(Bits(created->state.adaptation), Bits(SampleAdaptation()));

  StatusOr<ControllerRecord> read = store->GetController(created->id, kAlice);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(Bits(read->state.adaptation), Bits(SampleAdaptation()));
  StatusOr<ControllerStateRecord> state = store->GetControllerState(created->id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_EQ(Bits(state->adaptation), Bits(SampleAdaptation()));
  // 5 doubles of 8 bytes, stored as given.
  EXPECT_EQ(QueryBehindTheStore("SELECT length(adaptation) FROM controller_states"), "40");

  Reopen(store);
  ASSERT_NE(store, nullptr);
  read = store->GetController(created->id, kAlice);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectSameController(*read, *created);
}

TEST_P(StoreControllersTest, AControllerWithoutAdaptationStoresNull) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_EQ(QueryBehindTheStore("SELECT count(*) FROM controller_states WHERE adaptation IS NULL"), "1");
  StatusOr<ControllerRecord> read = store->GetController(created->id, kAlice);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_TRUE(read->state.adaptation.empty());
}

TEST_P(StoreControllersTest, AStateWriteReplacesTheAdaptationAndAnEmptyOneClearsIt) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ControllerRecord draft = SampleController(kAlice);
  draft.state.adaptation = SampleAdaptation();
  StatusOr<ControllerRecord> created = store->CreateController(draft);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  const std::string& id = created->id;

  ControllerStateRecord longer = StateAfter(1);
  longer.adaptation = {2.5, -0.0, 0.1, std::numeric_limits<double>::max(), -1.0 / 3.0, 7.0};
  ASSERT_EQ(store->UpdateControllerState(id, kAlice, 1, longer).value(), 2);
  StatusOr<ControllerStateRecord> state = store->GetControllerState(id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_EQ(Bits(state->adaptation), Bits(longer.adaptation));

  ControllerStateRecord shorter = StateAfter(2);
  shorter.adaptation = {std::numeric_limits<double>::denorm_min()};
  ASSERT_EQ(store->UpdateControllerState(id, kAlice, 2, shorter).value(), 3);
  state = store->GetControllerState(id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_EQ(Bits(state->adaptation), Bits(shorter.adaptation));

  ControllerStateRecord cleared = StateAfter(3);
  cleared.adaptation.clear();
  ASSERT_EQ(store->UpdateControllerState(id, kAlice, 3, cleared).value(), 4);
  StatusOr<ControllerRecord> read = store->GetController(id, kAlice);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_TRUE(read->state.adaptation.empty());
  EXPECT_EQ(read->state.revision, 4);
  EXPECT_EQ(Bits(read->state.plan), Bits(cleared.plan));
  EXPECT_EQ(QueryBehindTheStore("SELECT count(*) FROM controller_states WHERE adaptation IS NULL"), "1");
}

TEST_P(StoreControllersTest, AKeyedStateWriteStoresTheAdaptationWithItsAnswer) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  const std::string& id = created->id;

  const StoredAnswer answer{"step-0001", "digest-a", R"({"step":0,"u":[0.125]})"};
  ControllerStateRecord stepped = StateAfter(1);
  stepped.adaptation = SampleAdaptation();
  StatusOr<std::int64_t> revision = store->UpdateControllerState(id, kAlice, 1, stepped, &answer);
  ASSERT_TRUE(revision.ok()) << revision.status().ToString();
  EXPECT_EQ(*revision, 2);
  StatusOr<ControllerStateRecord> state = store->GetControllerState(id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_EQ(Bits(state->adaptation), Bits(SampleAdaptation()));
  EXPECT_EQ(state->revision, 2);
  StatusOr<std::optional<StoredAnswer>> found = store->FindAnswer(id, kAlice, answer.key);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  EXPECT_EQ(*found, answer);

  // A keyed reset clears it the same way.
  const StoredAnswer reset_answer{"reset-0001", "digest-b", R"({"step":0})"};
  ControllerStateRecord reset;
  reset.nominal = {4.0, 5.0};
  ASSERT_EQ(store->UpdateControllerState(id, kAlice, 2, reset, &reset_answer).value(), 3);
  state = store->GetControllerState(id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_TRUE(state->adaptation.empty());
}

TEST_P(StoreControllersTest, ANonFiniteAdaptationIsRefusedWithItsField) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  ControllerRecord bad_draft = SampleController(kAlice);
  bad_draft.state.adaptation = SampleAdaptation();
  bad_draft.state.adaptation[1] = std::numeric_limits<double>::quiet_NaN();
  StatusOr<ControllerRecord> refused = store->CreateController(bad_draft);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(refused.status().field(), "/state/adaptation/1");
  EXPECT_EQ(*store->CountAllControllers(), 0);

  StatusOr<ControllerRecord> good = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(good.ok());
  ControllerStateRecord bad_state = StateAfter(1);
  bad_state.adaptation = SampleAdaptation();
  bad_state.adaptation[4] = -std::numeric_limits<double>::infinity();
  StatusOr<std::int64_t> updated = store->UpdateControllerState(good->id, kAlice, 1, bad_state);
  ASSERT_FALSE(updated.ok());
  EXPECT_EQ(updated.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(updated.status().field(), "/adaptation/4");
  const StoredAnswer answer{"step-0001", "digest-a", "{}"};
  EXPECT_EQ(store->UpdateControllerState(good->id, kAlice, 1, bad_state, &answer).status().field(),
            "/adaptation/4");

  // Nothing was written by the refused updates.
  StatusOr<ControllerRecord> read = store->GetController(good->id, kAlice);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->state.revision, 1);
  EXPECT_TRUE(read->state.adaptation.empty());
  EXPECT_FALSE(store->FindAnswer(good->id, kAlice, answer.key)->has_value());
}

TEST_P(StoreControllersTest, OfRacingStepsOnOneRevisionExactlyOneWins) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(created.ok());
  constexpr int kThreads = 4;
  std::atomic<int> wins{0};
  std::atomic<int> conflicts{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      StatusOr<std::int64_t> result = store->UpdateControllerState(created->id, kAlice, 1, StateAfter(t + 1));
      if (result.ok()) {
        ++wins;
      } else if (result.status().message().find("revision conflict") != std::string::npos) {
        ++conflicts;
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(wins.load(), 1);
  EXPECT_EQ(conflicts.load(), kThreads - 1);
}

TEST_P(StoreControllersTest, ThreadsMayShareOneStore) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  constexpr int kThreads = 4;
  constexpr int kSteps = 20;
  std::vector<std::string> ids;
  for (int t = 0; t < kThreads; ++t) {
    StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
    ASSERT_TRUE(created.ok());
    ids.push_back(created->id);
  }
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      std::int64_t revision = 1;
      for (int k = 1; k <= kSteps; ++k) {
        StatusOr<std::int64_t> next = store->UpdateControllerState(ids[t], kAlice, revision, StateAfter(k));
        if (!next.ok()) {
          ++failures;
          return;
        }
        revision = *next;
        if (!store->GetController(ids[t], kAlice).ok()) ++failures;
        if (!store->ListControllers(kAlice).ok()) ++failures;
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  for (const std::string& id : ids) {
    StatusOr<ControllerRecord> read = store->GetController(id, kAlice);
    ASSERT_TRUE(read.ok());
    EXPECT_EQ(read->state.revision, kSteps + 1);
    EXPECT_EQ(read->state.step, kSteps);
  }
}

TEST_P(StoreControllersTest, DeleteRemovesTheControllerAndItsState) {
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
  ASSERT_TRUE(created.ok());
  ASSERT_TRUE(store->DeleteController(created->id, kAlice).ok());
  EXPECT_EQ(store->GetController(created->id, kAlice).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->UpdateControllerState(created->id, kAlice, 1, StateAfter(1)).status().code(),
            StatusCode::kNotFound);
  EXPECT_EQ(store->DeleteController(created->id, kAlice).code(), StatusCode::kNotFound);
  EXPECT_EQ(QueryBehindTheStore("SELECT count(*) FROM controller_states"), "0");
}

TEST(StoreTest, ADamagedStateBlobIsACorruptionStatusNotACrash) {
  TempDir dir;
  std::string id;
  {
    std::unique_ptr<Store> store = OpenOrDie(dir.path());
    StatusOr<ControllerRecord> created = store->CreateController(SampleController(kAlice));
    ASSERT_TRUE(created.ok());
    id = created->id;
  }
  // Past the schema's CHECK, as a damaged page would be.
  RawExecute(DatabaseFile(dir),
             "PRAGMA ignore_check_constraints = ON; UPDATE controller_states SET nominal = x'00010203040506070809'");
  std::unique_ptr<Store> store = OpenOrDie(dir.path());
  StatusOr<ControllerRecord> read = store->GetController(id, kAlice);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInternal);
  EXPECT_THAT(read.status().message(), HasSubstr("corrupt store"));
  EXPECT_THAT(read.status().message(), HasSubstr(id));
}

TEST_P(StoreControllersTest, ReopeningGivesIdenticalRecords) {
  std::vector<ControllerRecord> controllers;
  std::vector<ExperimentRecord> experiments;
  {
    std::unique_ptr<Store> store = Open();
    ASSERT_NE(store, nullptr);
    for (const char* owner : {kAlice, kBob}) {
      StatusOr<ControllerRecord> created = store->CreateController(SampleController(owner));
      ASSERT_TRUE(created.ok());
      StatusOr<std::int64_t> revision = store->UpdateControllerState(created->id, owner, 1, StateAfter(5));
      ASSERT_TRUE(revision.ok());
      StatusOr<ControllerRecord> read = store->GetController(created->id, owner);
      ASSERT_TRUE(read.ok());
      controllers.push_back(*read);

      StatusOr<ExperimentRecord> experiment = store->CreateExperiment(owner, R"({"runs":2})", 2);
      ASSERT_TRUE(experiment.ok());
      ASSERT_TRUE(store->AppendExperimentRun(experiment->id, 0, R"({"cost":1.5})").ok());
      StatusOr<ExperimentRecord> finished =
          store->FinishExperiment(experiment->id, ExperimentStatus::kDone, R"({"mean":1.5})", "");
      ASSERT_TRUE(finished.ok());
      experiments.push_back(*finished);
    }
  }
  std::unique_ptr<Store> store = Open();
  ASSERT_NE(store, nullptr);
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    StatusOr<ControllerRecord> read = store->GetController(controllers[i].id, controllers[i].owner);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    ExpectSameController(*read, controllers[i]);
    StatusOr<ExperimentRecord> experiment = store->GetExperiment(experiments[i].id, experiments[i].owner);
    ASSERT_TRUE(experiment.ok());
    EXPECT_EQ(*experiment, experiments[i]);
    StatusOr<std::vector<ExperimentRunRecord>> runs = store->ExperimentRuns(experiments[i].id);
    ASSERT_TRUE(runs.ok());
    EXPECT_EQ(*runs, (std::vector<ExperimentRunRecord>{{0, R"({"cost":1.5})"}}));
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreControllersTest, testing::kEveryBackend, testing::BackendName);

}  // namespace
}  // namespace drc::store
