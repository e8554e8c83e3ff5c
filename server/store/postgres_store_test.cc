// Tests of what only PostgresStore does: two stores on one database acting
// as two replicas (leases, answering claims, run claims, the revision
// compare-and-swap, a replica killed mid-run), a server restart and a
// statement timeout, the schema's refusals, the URL's password, and the
// mapping of the server's errors. On the test binary's PostgreSQL server
// (postgres_test_server.h), a fresh database per test.
#include "server/store/postgres_store.h"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/store/postgres_connection.h"
#include "server/store/postgres_schema.h"
#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::kAlice;
using testing::RawPostgres;
using Clock = std::chrono::steady_clock;

class PostgresStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = testing::SharedPostgresServer();
    if (server_ == nullptr) return;
    database_ = testing::FreshDatabaseName();
    ASSERT_TRUE(server_->CreateDatabase(database_));
  }
  void TearDown() override {
    if (server_ != nullptr && !database_.empty()) server_->DropDatabase(database_);
  }

  std::string url() const { return server_->url(database_); }

  // A store (a replica) on this test's database; null with a test failure
  // when it does not open.
  std::unique_ptr<PostgresStore> OpenReplica(const StoreOptions& options = {}) {
    StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open(url(), options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(*store) : nullptr;
  }

  ControllerRecord Controller() const {
    ControllerRecord record;
    record.owner = kAlice;
    record.spec_json = "{}";
    record.scenario_rows = 1;
    record.scenario_cols = 2;
    record.scenarios = {0.5, -0.25};
    record.state.nominal = {1.0};
    return record;
  }

  testing::PostgresTestServer* server_ = nullptr;
  std::string database_;
};

ControllerStateRecord StateAt(std::int64_t step) {
  ControllerStateRecord state;
  state.step = step;
  state.nominal = {static_cast<double>(step)};
  state.has_plan = true;
  state.plan = {0.5 * static_cast<double>(step)};
  return state;
}

// ---- Two replicas -------------------------------------------------------------------

TEST_F(PostgresStoreTest, ALeaseHeldByOneReplicaBlocksTheOtherUntilReleased) {
  std::unique_ptr<PostgresStore> first = OpenReplica();
  std::unique_ptr<PostgresStore> second = OpenReplica();
  ASSERT_TRUE(first != nullptr && second != nullptr);
  StatusOr<std::unique_ptr<ControllerLease>> held = first->LeaseController("c1", Clock::now());
  ASSERT_TRUE(held.ok()) << held.status().ToString();
  StatusOr<std::unique_ptr<ControllerLease>> refused =
      second->LeaseController("c1", Clock::now() + std::chrono::milliseconds(100));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kUnavailable);
  EXPECT_TRUE(second->LeaseController("c2", Clock::now()).ok());

  // Waiting on the other replica ends within milliseconds of its release.
  std::thread release([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    held->reset();
  });
  const auto start = Clock::now();
  StatusOr<std::unique_ptr<ControllerLease>> taken = second->LeaseController("c1", start + std::chrono::seconds(10));
  release.join();
  ASSERT_TRUE(taken.ok()) << taken.status().ToString();
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(2));
  EXPECT_FALSE(first->LeaseController("c1", Clock::now()).ok());
}

TEST_F(PostgresStoreTest, ALeaseIsReleasedWhenItsStoreIsDestroyed) {
  std::unique_ptr<PostgresStore> first = OpenReplica();
  std::unique_ptr<PostgresStore> second = OpenReplica();
  ASSERT_TRUE(first != nullptr && second != nullptr);
  StatusOr<std::unique_ptr<ControllerLease>> held = first->LeaseController("c1", Clock::now());
  ASSERT_TRUE(held.ok());
  EXPECT_FALSE(second->LeaseController("c1", Clock::now()).ok());
  // The store goes first, with the lease still alive: its session closes.
  first.reset();
  StatusOr<std::unique_ptr<ControllerLease>> taken =
      second->LeaseController("c1", Clock::now() + std::chrono::seconds(5));
  EXPECT_TRUE(taken.ok()) << taken.status().ToString();
  held->reset();  // after its store: no round trip, no crash
}

TEST_F(PostgresStoreTest, TheFirstReplicaToAskAnswersUntilItIsGone) {
  std::unique_ptr<PostgresStore> first = OpenReplica();
  std::unique_ptr<PostgresStore> second = OpenReplica();
  ASSERT_TRUE(first != nullptr && second != nullptr);
  EXPECT_TRUE(first->ClaimAnswering("c1").value());
  EXPECT_FALSE(second->ClaimAnswering("c1").value());
  EXPECT_TRUE(first->ClaimAnswering("c1").value());
  EXPECT_FALSE(second->ClaimAnswering("c1").value());
  EXPECT_TRUE(second->ClaimAnswering("c2").value());
  EXPECT_FALSE(first->ClaimAnswering("c2").value());
  // A lease of the same id is another lock: answering does not block it.
  EXPECT_TRUE(second->LeaseController("c1", Clock::now()).ok());
  first.reset();
  EXPECT_TRUE(second->ClaimAnswering("c1").value());
}

TEST_F(PostgresStoreTest, TwoReplicasClaimingTogetherNeverGetTheSameRun) {
  std::unique_ptr<PostgresStore> first = OpenReplica();
  std::unique_ptr<PostgresStore> second = OpenReplica();
  ASSERT_TRUE(first != nullptr && second != nullptr);
  constexpr int kRuns = 60;
  StatusOr<ExperimentRecord> experiment = first->CreateExperiment(kAlice, "{}", kRuns);
  ASSERT_TRUE(experiment.ok());
  std::mutex mutex;
  std::vector<std::int64_t> claimed;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (Store* store : {static_cast<Store*>(first.get()), static_cast<Store*>(second.get())}) {
    for (int t = 0; t < 2; ++t) {
      threads.emplace_back([&, store] {
        while (true) {
          StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
          if (!claim.ok()) {
            ADD_FAILURE() << claim.status().ToString();
            ++failures;
            return;
          }
          if (*claim == nullptr) return;
          const std::int64_t run = (*claim)->run_index();
          // Hold the claim a little, so that the replicas overlap.
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          StatusOr<ExperimentRecord> recorded = (*claim)->Record(R"({"run":)" + std::to_string(run) + "}");
          if (!recorded.ok()) ++failures;
          std::lock_guard<std::mutex> guard(mutex);
          claimed.push_back(run);
        }
      });
    }
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  std::sort(claimed.begin(), claimed.end());
  std::vector<std::int64_t> every(kRuns);
  for (int i = 0; i < kRuns; ++i) every[i] = i;
  EXPECT_EQ(claimed, every);
  EXPECT_EQ(second->GetExperiment(experiment->id, kAlice)->runs_done, kRuns);
  EXPECT_EQ(first->ExperimentRuns(experiment->id)->size(), static_cast<std::size_t>(kRuns));
}

// A replica killed (SIGKILL) while it holds a run claim: a child process
// opens its own store, claims, says which run, and is killed; the server
// aborts its transaction when its socket closes, and the run is claimable
// again.
TEST_F(PostgresStoreTest, TheClaimOfAKilledReplicaIsClaimableAgain) {
  {
    std::unique_ptr<PostgresStore> setup = OpenReplica();
    ASSERT_NE(setup, nullptr);
    ASSERT_TRUE(setup->CreateExperiment(kAlice, "{}", 3).ok());
  }
  int pipe_ends[2];
  ASSERT_EQ(::pipe(pipe_ends), 0);
  // No other thread runs now, so the child may use the store's code.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_ends[0]);
    StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open(url());
    if (!store.ok()) ::_exit(2);
    StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = (*store)->ClaimExperimentRun();
    if (!claim.ok() || *claim == nullptr) ::_exit(3);
    const char run = static_cast<char>('0' + (*claim)->run_index());
    if (::write(pipe_ends[1], &run, 1) != 1) ::_exit(4);
    while (true) ::pause();
  }
  ::close(pipe_ends[1]);
  pollfd readable{pipe_ends[0], POLLIN, 0};
  char run = 0;
  const bool told = ::poll(&readable, 1, 30'000) == 1 && ::read(pipe_ends[0], &run, 1) == 1;
  ::close(pipe_ends[0]);

  // While the child lives, its run is skipped. (Asserted after the kill,
  // so that a failure never leaves the child running.)
  std::unique_ptr<PostgresStore> store = told ? OpenReplica() : nullptr;
  std::int64_t claimed_beside_it = -1;
  if (store != nullptr) {
    StatusOr<std::unique_ptr<ExperimentRunClaim>> next = store->ClaimExperimentRun();
    if (next.ok() && *next != nullptr) claimed_beside_it = (*next)->run_index();
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(told) << "the child did not claim a run (exit status " << status << ")";
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(run, '0');
  EXPECT_EQ(claimed_beside_it, 1);
  // The server notices the closed socket at once; allow it a few seconds.
  std::int64_t reclaimed = -1;
  for (const auto deadline = Clock::now() + std::chrono::seconds(10); Clock::now() < deadline && reclaimed != 0;) {
    StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
    ASSERT_TRUE(claim.ok()) << claim.status().ToString();
    if (*claim != nullptr) reclaimed = (*claim)->run_index();
    if (reclaimed != 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(reclaimed, 0);
}

TEST_F(PostgresStoreTest, TheRevisionCompareAndSwapHoldsAcrossReplicas) {
  std::unique_ptr<PostgresStore> first = OpenReplica();
  std::unique_ptr<PostgresStore> second = OpenReplica();
  ASSERT_TRUE(first != nullptr && second != nullptr);
  StatusOr<ControllerRecord> created = first->CreateController(Controller());
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  const std::int64_t read_by_second = second->GetControllerState(created->id, kAlice)->revision;
  ASSERT_EQ(read_by_second, 1);
  ASSERT_EQ(*first->UpdateControllerState(created->id, kAlice, 1, StateAt(1)), 2);
  StatusOr<std::int64_t> stale = second->UpdateControllerState(created->id, kAlice, read_by_second, StateAt(9));
  ASSERT_FALSE(stale.ok());
  EXPECT_EQ(stale.status().code(), StatusCode::kAborted);
  EXPECT_THAT(stale.status().message(), HasSubstr("revision conflict"));
  StatusOr<ControllerStateRecord> state = second->GetControllerState(created->id, kAlice);
  ASSERT_TRUE(state.ok());
  ControllerStateRecord expected = StateAt(1);
  expected.revision = 2;
  EXPECT_EQ(*state, expected);
  EXPECT_EQ(first->commit_counts().writes, 1u);
  EXPECT_EQ(first->commit_counts().commits, 1u);
  EXPECT_EQ(second->commit_counts().writes, 0u);
}

// ---- A server restart, a timeout, a busy pool -----------------------------------------------

TEST_F(PostgresStoreTest, AServerRestartIsUnavailableOnceAndThenTheStoreWorksAgain) {
  std::unique_ptr<PostgresStore> first = OpenReplica();
  std::unique_ptr<PostgresStore> second = OpenReplica();
  ASSERT_TRUE(first != nullptr && second != nullptr);
  StatusOr<ControllerRecord> created = first->CreateController(Controller());
  ASSERT_TRUE(created.ok());
  EXPECT_TRUE(first->ClaimAnswering("c1").value());
  EXPECT_FALSE(second->ClaimAnswering("c1").value());

  ASSERT_TRUE(server_->Restart()) << server_->Log();
  StatusOr<ControllerRecord> during = first->GetController(created->id, kAlice);
  ASSERT_FALSE(during.ok());
  EXPECT_EQ(during.status().code(), StatusCode::kUnavailable) << during.status().ToString();
  EXPECT_THAT(during.status().message(), HasSubstr("127.0.0.1:" + std::to_string(server_->port())));
  StatusOr<ControllerRecord> after = first->GetController(created->id, kAlice);
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_EQ(after->id, created->id);
  EXPECT_TRUE(first->UpdateControllerState(created->id, kAlice, 1, StateAt(1)).ok());

  // The restart ended every advisory lock: the replica that asks first now
  // answers, and the one that answered before learns that it no longer does.
  EXPECT_TRUE(second->ClaimAnswering("c1").value());
  EXPECT_FALSE(first->ClaimAnswering("c1").value());
  EXPECT_TRUE(first->LeaseController("c1", Clock::now() + std::chrono::seconds(1)).ok());
}

TEST_F(PostgresStoreTest, AStoppedServerIsUnavailableUntilItStartsAgain) {
  std::unique_ptr<PostgresStore> store = OpenReplica();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateController(Controller()).ok());
  ASSERT_TRUE(server_->Stop()) << server_->Log();
  // The pooled session breaks, then connecting is refused: kUnavailable
  // every time, at once, for the pool and the lock session alike.
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto start = Clock::now();
    StatusOr<std::int64_t> down = store->CountAllControllers();
    ASSERT_FALSE(down.ok());
    EXPECT_EQ(down.status().code(), StatusCode::kUnavailable) << down.status().ToString();
    EXPECT_LT(Clock::now() - start, std::chrono::seconds(3));
  }
  StatusOr<bool> answering = store->ClaimAnswering("c1");
  ASSERT_FALSE(answering.ok());
  EXPECT_EQ(answering.status().code(), StatusCode::kUnavailable);
  ASSERT_TRUE(server_->Start()) << server_->Log();
  EXPECT_EQ(store->CountAllControllers().value(), 1);
  EXPECT_TRUE(store->ClaimAnswering("c1").value());
}

TEST_F(PostgresStoreTest, AStatementTimeoutIsUnavailableAndTheStoreGoesOn) {
  StoreOptions options;
  options.statement_timeout = std::chrono::milliseconds(300);
  std::unique_ptr<PostgresStore> store = OpenReplica(options);
  ASSERT_NE(store, nullptr);
  RawPostgres blocker(url());
  blocker.Execute("BEGIN; LOCK TABLE controllers IN ACCESS EXCLUSIVE MODE");
  const auto start = Clock::now();
  StatusOr<std::int64_t> blocked = store->CountAllControllers();
  ASSERT_FALSE(blocked.ok());
  EXPECT_EQ(blocked.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(blocked.status().message(), HasSubstr("57014"));
  EXPECT_GE(Clock::now() - start, std::chrono::milliseconds(300));
  blocker.Execute("ROLLBACK");
  EXPECT_EQ(store->CountAllControllers().value(), 0);
}

TEST_F(PostgresStoreTest, AllConnectionsBusyIsUnavailableAfterTheStatementTimeout) {
  StoreOptions options;
  options.max_connections = 2;  // one pooled connection besides the lock session
  options.statement_timeout = std::chrono::milliseconds(200);
  std::unique_ptr<PostgresStore> store = OpenReplica(options);
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateExperiment(kAlice, "{}", 2).ok());
  StatusOr<std::unique_ptr<ExperimentRunClaim>> claim = store->ClaimExperimentRun();
  ASSERT_TRUE(claim.ok() && *claim != nullptr);
  StatusOr<std::int64_t> busy = store->CountAllControllers();
  ASSERT_FALSE(busy.ok());
  EXPECT_EQ(busy.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(busy.status().message(), HasSubstr("busy"));
  // Leases use the lock session, not the pool.
  EXPECT_TRUE(store->LeaseController("c1", Clock::now()).ok());
  ASSERT_TRUE((*claim)->Record("{}").ok());
  claim->reset();
  EXPECT_EQ(store->CountAllControllers().value(), 0);
}

// ---- The schema -------------------------------------------------------------------------

TEST_F(PostgresStoreTest, OpenMigratesOnceEvenWhenReplicasStartTogether) {
  std::vector<std::thread> threads;
  std::atomic<int> opened{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open(url());
      if (store.ok()) ++opened;
      else ADD_FAILURE() << store.status().ToString();
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(opened.load(), 4);
  RawPostgres raw(url());
  EXPECT_EQ(raw.Query("SELECT count(*) FROM schema_version"), "1");
  EXPECT_EQ(raw.Query("SELECT version FROM schema_version"), "2");
  EXPECT_EQ(raw.Query("SELECT count(*) FROM pg_tables WHERE tablename IN ('controllers', 'controller_states', "
                      "'controller_answers', 'experiments', 'experiment_runs')"),
            "5");
}

TEST_F(PostgresStoreTest, ANewerSchemaVersionIsRefused) {
  ASSERT_NE(OpenReplica(), nullptr);
  RawPostgres(url()).Execute("UPDATE schema_version SET version = 3");
  StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open(url());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInternal);
  EXPECT_THAT(store.status().message(), HasSubstr("newer"));
  EXPECT_THAT(store.status().message(), HasSubstr(database_));
}

TEST_F(PostgresStoreTest, AVersionOneDatabaseGainsTheAdaptationColumnAndKeepsItsControllers) {
  const std::string id = "0123456789abcdef0123456789abcdef";
  const std::vector<double> scenarios = {0.1, -0.0};
  const std::vector<double> nominal = {std::numeric_limits<double>::denorm_min()};
  const std::vector<double> plan = {-0.0, 0.1, 2.5};
  {
    // Made by the statements that made version 1 databases in the field,
    // with a controller written as a version 1 drcd wrote it.
    StatusOr<PostgresSettings> settings = ParsePostgresUrl(url());
    ASSERT_TRUE(settings.ok()) << settings.status().ToString();
    StatusOr<std::unique_ptr<PostgresConnection>> connection = PostgresConnection::Connect(*settings);
    ASSERT_TRUE(connection.ok()) << connection.status().ToString();
    const Status migrated = MigratePostgresSchemaToVersion(**connection, 1);
    ASSERT_TRUE(migrated.ok()) << migrated.ToString();
  }
  RawPostgres raw(url());
  ASSERT_TRUE(raw.Execute(
      "INSERT INTO controllers (id, owner, spec_json, scenario_rows, scenario_cols, scenarios, created_unix_ms) "
      "VALUES ('" + id + "', '" + kAlice + "', '{}', 1, 2, '\\x" + testing::HexOf(scenarios) +
      "', 1700000000000); "
      "INSERT INTO controller_states (controller_id, step, nominal, plan, revision, updated_unix_ms) "
      "VALUES ('" + id + "', 4, '\\x" + testing::HexOf(nominal) + "', '\\x" + testing::HexOf(plan) +
      "', 5, 1700000000001)"));
  const std::string has_column =
      "SELECT count(*) FROM information_schema.columns "
      "WHERE table_name = 'controller_states' AND column_name = 'adaptation'";
  ASSERT_EQ(raw.Query("SELECT version FROM schema_version"), "1");
  ASSERT_EQ(raw.Query(has_column), "0");

  std::unique_ptr<PostgresStore> store = OpenReplica();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(raw.Query("SELECT version FROM schema_version"), "2");
  EXPECT_EQ(raw.Query(has_column), "1");
  testing::ExpectMigratedControllerTakesAnAdaptation(*store, id, scenarios, nominal, plan);
}

TEST_F(PostgresStoreTest, AnotherApplicationsControllersTableIsNotWrittenInto) {
  RawPostgres(url()).Execute("CREATE TABLE controllers (name text)");
  StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open(url());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInternal);
  EXPECT_THAT(store.status().message(), HasSubstr("not a drcd store"));
  EXPECT_EQ(RawPostgres(url()).Query("SELECT to_regclass('schema_version') IS NULL"), "t");
}

TEST_F(PostgresStoreTest, ADamagedStateIsACorruptionStatusNotACrash) {
  std::unique_ptr<PostgresStore> store = OpenReplica();
  ASSERT_NE(store, nullptr);
  StatusOr<ControllerRecord> created = store->CreateController(Controller());
  ASSERT_TRUE(created.ok());
  // Past the schema's CHECK, as a hand edit or a foreign restore would be.
  RawPostgres(url()).Execute(
      "ALTER TABLE controller_states DROP CONSTRAINT controller_states_nominal_check; "
      "UPDATE controller_states SET nominal = '\\x00010203040506070809'::bytea");
  StatusOr<ControllerRecord> read = store->GetController(created->id, kAlice);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInternal);
  EXPECT_THAT(read.status().message(), HasSubstr("corrupt store"));
  EXPECT_THAT(read.status().message(), HasSubstr(created->id));
}

TEST_F(PostgresStoreTest, DoublesAreStoredAsTheirEightLittleEndianBytes) {
  std::unique_ptr<PostgresStore> store = OpenReplica();
  ASSERT_NE(store, nullptr);
  ControllerRecord draft = Controller();
  draft.scenarios = {1.0, -0.0};
  StatusOr<ControllerRecord> created = store->CreateController(draft);
  ASSERT_TRUE(created.ok());
  EXPECT_EQ(RawPostgres(url()).Query("SELECT encode(scenarios, 'hex') FROM controllers"),
            "000000000000f03f0000000000000080");
}

// ---- Options and URLs ---------------------------------------------------------------------

TEST_F(PostgresStoreTest, TheLocationShowsTheUrlWithoutItsPassword) {
  const std::string port = std::to_string(server_->port());
  // Trust authentication ignores the password; the URL still carries it.
  const std::string with_password = "postgresql://drc:s3cret@127.0.0.1:" + port + "/" + database_;
  StatusOr<std::unique_ptr<Store>> store = OpenStore(with_password);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  EXPECT_EQ((*store)->location(), "postgresql://drc@127.0.0.1:" + port + "/" + database_);
  StatusOr<std::unique_ptr<PostgresStore>> queried =
      PostgresStore::Open(url() + "?password=s3cret&application_name=drcd-test");
  ASSERT_TRUE(queried.ok()) << queried.status().ToString();
  EXPECT_EQ((*queried)->location(), url() + "?application_name=drcd-test");
}

TEST(PostgresStoreUrlTest, PasswordsAreRemovedFromUrls) {
  EXPECT_EQ(WithoutPassword("postgresql://u:p@h:1/d"), "postgresql://u@h:1/d");
  EXPECT_EQ(WithoutPassword("postgres://u:p%40ss@h/d?sslmode=require"), "postgres://u@h/d?sslmode=require");
  EXPECT_EQ(WithoutPassword("postgresql://u@h/d"), "postgresql://u@h/d");
  EXPECT_EQ(WithoutPassword("postgresql://h/d?password=p"), "postgresql://h/d");
  EXPECT_EQ(WithoutPassword("postgresql://h/d?a=1&password=p&b=2"), "postgresql://h/d?a=1&b=2");
  EXPECT_EQ(WithoutPassword("postgresql://u:@h/d"), "postgresql://u@h/d");
}

TEST(PostgresStoreUrlTest, BadOptionsAndUrlsAreInvalidAndNameNoPassword) {
  StoreOptions one_connection;
  one_connection.max_connections = 1;
  EXPECT_EQ(PostgresStore::Open("postgresql://h/d", one_connection).status().field(), "/max_connections");
  EXPECT_EQ(PostgresStore::Open("postgresql://h/d", StoreOptions{4096}).status().field(), "/max_database_bytes");
  StatusOr<std::unique_ptr<PostgresStore>> malformed = PostgresStore::Open("postgresql://u:s3cret@h/d?nonsense=1");
  ASSERT_FALSE(malformed.ok());
  EXPECT_EQ(malformed.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(malformed.status().message(), Not(HasSubstr("s3cret")));
  EXPECT_EQ(PostgresStore::Open("host=h dbname=d").status().code(), StatusCode::kInvalidArgument);
}

TEST(PostgresStoreUrlTest, AServerThatIsDownIsUnavailableNamingIt) {
  // Port 1 on the loopback: nothing listens, the connection is refused.
  StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open("postgresql://drc:s3cret@127.0.0.1:1/db");
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(store.status().message(), HasSubstr("127.0.0.1:1/db"));
  EXPECT_THAT(store.status().message(), Not(HasSubstr("s3cret")));
}

TEST(PostgresStoreUrlTest, ServerErrorsMapToTheStoresKindOfFailure) {
  const std::pair<const char*, StatusCode> cases[] = {
      {"", StatusCode::kUnavailable},          {"08006", StatusCode::kUnavailable},
      {"57P01", StatusCode::kUnavailable},     {"57P03", StatusCode::kUnavailable},
      {"57014", StatusCode::kUnavailable},     {"40001", StatusCode::kUnavailable},
      {"40P01", StatusCode::kUnavailable},     {"53300", StatusCode::kUnavailable},
      {"53100", StatusCode::kInsufficientStorage}, {"23505", StatusCode::kInternal},
      {"42P01", StatusCode::kInternal},        {"22021", StatusCode::kInvalidArgument},
  };
  for (const auto& [sqlstate, expected] : cases) {
    EXPECT_EQ(PostgresErrorCode(sqlstate), expected) << "SQLSTATE '" << sqlstate << "'";
  }
}

}  // namespace
}  // namespace drc::store
