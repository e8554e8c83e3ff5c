// Tests of opening a Store (data dir, schema, locks) against real SQLite files in temporary data dirs.
#include "server/store/sqlite_store.h"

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

#include "server/store/sqlite_handle.h"
#include "server/store/sqlite_store_schema.h"
#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::HasSubstr;
using testing::Bits;
using testing::kAlice;
using testing::OpenOrDie;
using testing::RawQuery;
using testing::TempDir;

std::string DatabaseFile(const TempDir& dir) { return dir.path() + "/" + SqliteStore::kDatabaseFileName; }

// ---- Opening ------------------------------------------------------------------------

TEST(StoreTest, OpenCreatesTheDataDirInWalModeAtTheLatestSchemaVersion) {
  TempDir dir;
  const std::string data_dir = dir.path() + "/nested/data";
  std::unique_ptr<SqliteStore> store = OpenOrDie(data_dir);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->data_dir(), data_dir);
  const std::string file = data_dir + "/" + SqliteStore::kDatabaseFileName;
  // Asked on a second connection: WAL is a property of the file, not of the
  // store's connection.
  EXPECT_EQ(RawQuery(file, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(RawQuery(file, "SELECT version FROM schema_version"), "3");
}

TEST(StoreTest, ReopeningKeepsTheSchemaAndMigratesNothingTwice) {
  TempDir dir;
  OpenOrDie(dir.path()).reset();
  OpenOrDie(dir.path()).reset();
  EXPECT_EQ(RawQuery(DatabaseFile(dir), "SELECT count(*) FROM schema_version"), "1");
  EXPECT_EQ(RawQuery(DatabaseFile(dir), "SELECT version FROM schema_version"), "3");
}

TEST(StoreTest, AFileThatIsNotSqliteGivesAStatusNamingIt) {
  TempDir dir;
  {
    std::ofstream garbage(DatabaseFile(dir), std::ios::binary);
    for (int i = 0; i < 512; ++i) garbage << "this is not a database ";
  }
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInternal);
  EXPECT_THAT(store.status().message(), HasSubstr(DatabaseFile(dir)));
  EXPECT_THAT(store.status().message(), HasSubstr("not a database"));
}

TEST(StoreTest, AnotherApplicationsDatabaseIsNotWrittenInto) {
  TempDir dir;
  RawQuery(DatabaseFile(dir), "CREATE TABLE invoices (id INTEGER PRIMARY KEY)");
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path());
  ASSERT_FALSE(store.ok());
  EXPECT_THAT(store.status().message(), HasSubstr("not a drcd store"));
  EXPECT_EQ(RawQuery(DatabaseFile(dir), "SELECT count(*) FROM sqlite_schema WHERE name = 'controllers'"), "0");
}

TEST(StoreTest, ANewerSchemaIsRefused) {
  TempDir dir;
  OpenOrDie(dir.path()).reset();
  RawQuery(DatabaseFile(dir), "UPDATE schema_version SET version = 4");
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path());
  ASSERT_FALSE(store.ok());
  EXPECT_THAT(store.status().message(), HasSubstr("newer"));
}

TEST(StoreTest, AVersionTwoFileGainsTheAdaptationColumnAndKeepsItsControllers) {
  TempDir dir;
  const std::string file = DatabaseFile(dir);
  const std::string id = "0123456789abcdef0123456789abcdef";
  const std::vector<double> scenarios = {0.1, -0.0};
  const std::vector<double> nominal = {std::numeric_limits<double>::denorm_min(), 1.0 / 3.0};
  const std::vector<double> plan = {-0.0, 0.1, 2.5};
  {
    // Made by the statements that made version 2 files in the field, with
    // a controller written as a version 2 drcd wrote it.
    StatusOr<SqliteDatabase> db = SqliteDatabase::Open(file);
    ASSERT_TRUE(db.ok()) << db.status().ToString();
    ASSERT_TRUE(MigrateToVersion(*db, 2).ok());
    const std::string rows =
        "INSERT INTO controllers (id, owner, spec_json, scenario_rows, scenario_cols, scenarios, created_unix_ms) "
        "VALUES ('" + id + "', '" + kAlice + "', '{}', 1, 2, x'" + testing::HexOf(scenarios) +
        "', 1700000000000);"
        "INSERT INTO controller_states (controller_id, step, nominal, plan, revision, updated_unix_ms) "
        "VALUES ('" + id + "', 4, x'" + testing::HexOf(nominal) + "', x'" + testing::HexOf(plan) +
        "', 5, 1700000000001);";
    ASSERT_TRUE(db->Execute(rows.c_str()).ok());
  }
  ASSERT_EQ(RawQuery(file, "SELECT version FROM schema_version"), "2");
  ASSERT_EQ(RawQuery(file, "SELECT count(*) FROM pragma_table_info('controller_states') WHERE name = 'adaptation'"),
            "0");

  std::unique_ptr<SqliteStore> store = OpenOrDie(dir.path());
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(RawQuery(file, "SELECT version FROM schema_version"), "3");
  EXPECT_EQ(RawQuery(file, "SELECT count(*) FROM pragma_table_info('controller_states') WHERE name = 'adaptation'"),
            "1");
  testing::ExpectMigratedControllerTakesAnAdaptation(*store, id, scenarios, nominal, plan);
}

TEST(StoreTest, ADataDirUnderAFileGivesAStatusNamingThePath) {
  TempDir dir;
  const std::string file = dir.path() + "/plain-file";
  std::ofstream(file) << "x";
  const std::string data_dir = file + "/data";
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(data_dir);
  ASSERT_FALSE(store.ok());
  EXPECT_THAT(store.status().message(), HasSubstr(data_dir));
}

TEST(StoreTest, AReadOnlyDataDirGivesAStatusNamingThePath) {
  if (geteuid() == 0) GTEST_SKIP() << "root writes through directory permissions";
  TempDir dir;
  ASSERT_EQ(chmod(dir.path().c_str(), 0500), 0);
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path());
  ASSERT_FALSE(store.ok());
  EXPECT_THAT(store.status().message(), HasSubstr(dir.path()));
}

TEST(StoreTest, AReadOnlyDatabaseFileGivesAStatusInsteadOfFailingLater) {
  if (geteuid() == 0) GTEST_SKIP() << "root writes through file permissions";
  TempDir dir;
  OpenOrDie(dir.path()).reset();
  ASSERT_EQ(chmod(DatabaseFile(dir).c_str(), 0400), 0);
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path());
  ASSERT_FALSE(store.ok());
  EXPECT_THAT(store.status().message(), HasSubstr(DatabaseFile(dir)));
}

TEST(StoreTest, ASecondStoreOnTheSameDataDirIsUnavailable) {
  TempDir dir;
  std::unique_ptr<SqliteStore> first = OpenOrDie(dir.path());
  StatusOr<std::unique_ptr<SqliteStore>> second = SqliteStore::Open(dir.path());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(second.status().message(), HasSubstr(dir.path()));
  first.reset();
  EXPECT_NE(OpenOrDie(dir.path()), nullptr);
}

TEST(StoreTest, AnEmptyDataDirIsInvalid) {
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open("");
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInvalidArgument);
}

TEST(StoreTest, StatusNamesAreTheApiWords) {
  EXPECT_STREQ(ExperimentStatusName(ExperimentStatus::kQueued), "queued");
  EXPECT_STREQ(ExperimentStatusName(ExperimentStatus::kRunning), "running");
  EXPECT_STREQ(ExperimentStatusName(ExperimentStatus::kDone), "done");
  EXPECT_STREQ(ExperimentStatusName(ExperimentStatus::kFailed), "failed");
  EXPECT_STREQ(ExperimentStatusName(ExperimentStatus::kCancelled), "cancelled");
  EXPECT_FALSE(IsTerminal(ExperimentStatus::kRunning));
  EXPECT_TRUE(IsTerminal(ExperimentStatus::kCancelled));
}

}  // namespace
}  // namespace drc::store
