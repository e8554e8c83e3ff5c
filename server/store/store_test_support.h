#pragma once

// Helpers shared by the store's tests: a temporary data dir and a raw
// SQLite connection for looking at the file behind the Store's back, and
// the fixture of the tests that run on both backends (a fresh SQLite data
// dir, or a fresh database on the test binary's PostgreSQL server).

#include <sqlite3.h>
#include <stdlib.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/double_blob.h"
#include "server/store/postgres_test_server.h"
#include "server/store/sqlite_store.h"
#include "server/store/store.h"

namespace drc::store::testing {

/// A fresh directory under ::testing::TempDir(), removed with its contents
/// at the end of the scope.
class TempDir {
 public:
  TempDir() {
    std::string pattern = ::testing::TempDir() + "drc_store_XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) ADD_FAILURE() << "mkdtemp failed for " << pattern;
    path_ = pattern;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all, ignored);
    std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Runs `sql` on a separate connection to `file` and returns the first
/// column of the first row as text ("" when there is no row).
inline std::string RawQuery(const std::string& file, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string result;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << "raw open of " << file << ": " << sqlite3_errmsg(db);
    sqlite3_close(db);
    return result;
  }
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << "raw prepare of " << sql << ": " << sqlite3_errmsg(db);
  } else {
    const int rc = sqlite3_step(statement);
    if (rc == SQLITE_ROW) {
      const unsigned char* text = sqlite3_column_text(statement, 0);
      if (text != nullptr) result = reinterpret_cast<const char*>(text);
    } else if (rc != SQLITE_DONE) {
      ADD_FAILURE() << "raw step of " << sql << ": " << sqlite3_errmsg(db);
    }
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return result;
}

/// Runs `sql` (any number of statements) on a separate connection to `file`.
inline void RawExecute(const std::string& file, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << "raw open of " << file << ": " << sqlite3_errmsg(db);
  } else if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << "raw exec of " << sql << ": " << sqlite3_errmsg(db);
  }
  sqlite3_close(db);
}

/// Two owner keys (as the daemon's hashed tokens would be).
inline constexpr const char* kAlice = "owner-hash-alice";
inline constexpr const char* kBob = "owner-hash-bob";

/// Opens a SQLite store in `dir`, adding a test failure (and returning
/// null) when that fails.
inline std::unique_ptr<SqliteStore> OpenOrDie(const std::string& dir, const StoreOptions& options = {}) {
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir, options);
  EXPECT_TRUE(store.ok()) << store.status().ToString();
  return store.ok() ? std::move(*store) : nullptr;
}

/// The backends a value-parameterized store test runs on.
enum class Backend { kSqlite, kPostgres };

/// How gtest (and so ctest's test list) shows a Backend parameter.
inline void PrintTo(Backend backend, std::ostream* out) {
  *out << (backend == Backend::kSqlite ? "SQLite" : "PostgreSQL");
}

/// "Sqlite" or "Postgres": the suffix of a test's name.
inline std::string BackendName(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::kSqlite ? "Sqlite" : "Postgres";
}

/// Every backend, for INSTANTIATE_TEST_SUITE_P(Backends, Suite, kEveryBackend, BackendName).
inline const auto kEveryBackend = ::testing::Values(Backend::kSqlite, Backend::kPostgres);

/// The fixture of the tests that hold on both backends: a fresh store
/// location per test (a TempDir; or a fresh database on the shared test
/// server, dropped after the test), and Open on it.
class StoreBackendTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::kSqlite) {
      dir_ = std::make_unique<TempDir>();
      location_ = dir_->path();
      return;
    }
    server_ = SharedPostgresServer();
    if (server_ == nullptr) return;
    database_ = FreshDatabaseName();
    ASSERT_TRUE(server_->CreateDatabase(database_));
    location_ = server_->url(database_);
  }

  void TearDown() override {
    if (server_ != nullptr && !database_.empty()) server_->DropDatabase(database_);
  }

  /// Opens a store on this test's location (OpenStore, as the daemon
  /// does); adds a test failure and returns null when that fails. Opened
  /// again after the previous one is destroyed, it is the reopened store.
  std::unique_ptr<Store> Open(const StoreOptions& options = {}) {
    StatusOr<std::unique_ptr<Store>> store = OpenStore(location_, options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(*store) : nullptr;
  }

  /// Closes `store` and opens the same location again.
  void Reopen(std::unique_ptr<Store>& store, const StoreOptions& options = {}) {
    store.reset();
    store = Open(options);
  }

  /// Runs `sql` on a separate connection to this test's database (both
  /// schemas name their tables alike) and returns the first column of the
  /// first row as text ("" when there is no row).
  std::string QueryBehindTheStore(const std::string& sql) {
    if (GetParam() == Backend::kSqlite) return RawQuery(location_ + "/" + SqliteStore::kDatabaseFileName, sql);
    RawPostgres raw(location_);
    return raw.Query(sql);
  }

  Backend backend() const { return GetParam(); }
  /// The data dir or the database URL.
  const std::string& location() const { return location_; }
  /// The PostgreSQL server (null for SQLite).
  PostgresTestServer* server() const { return server_; }

 private:
  std::unique_ptr<TempDir> dir_;
  PostgresTestServer* server_ = nullptr;
  std::string database_;
  std::string location_;
};

/// The bit patterns of `values`, for comparisons that tell -0.0 from 0.0.
inline std::vector<std::uint64_t> Bits(const std::vector<double>& values) {
  std::vector<std::uint64_t> bits;
  for (double value : values) bits.push_back(std::bit_cast<std::uint64_t>(value));
  return bits;
}

/// The stored form of `values` (EncodeDoubles) as lowercase hex digits, for
/// the BLOB literal of a row written behind the store's back (SQLite
/// x'...', PostgreSQL '\x...').
inline std::string HexOf(const std::vector<double>& values) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  for (unsigned char byte : EncodeDoubles(values)) {
    hex.push_back(kDigits[byte >> 4]);
    hex.push_back(kDigits[byte & 0x0f]);
  }
  return hex;
}

/// What a migration must keep of controller `id` of kAlice, written by hand
/// at the old schema version as step 4, revision 5, created at
/// 1700000000000, with these scenarios, nominal and plan: it reads back bit
/// for bit with no adaptation, and then stores one like a new controller.
inline void ExpectMigratedControllerTakesAnAdaptation(Store& store, const std::string& id,
                                                      const std::vector<double>& scenarios,
                                                      const std::vector<double>& nominal,
                                                      const std::vector<double>& plan) {
  StatusOr<ControllerRecord> read = store.GetController(id, kAlice);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->created_unix_ms, 1700000000000);
  EXPECT_EQ(Bits(read->scenarios), Bits(scenarios));
  EXPECT_EQ(read->state.step, 4);
  EXPECT_EQ(Bits(read->state.nominal), Bits(nominal));
  EXPECT_TRUE(read->state.has_plan);
  EXPECT_EQ(Bits(read->state.plan), Bits(plan));
  EXPECT_TRUE(read->state.adaptation.empty());
  EXPECT_EQ(read->state.revision, 5);

  ControllerStateRecord next = read->state;
  next.step = 5;
  next.adaptation = {0.1, -0.0, std::numeric_limits<double>::denorm_min()};
  ASSERT_EQ(store.UpdateControllerState(id, kAlice, 5, next).value(), 6);
  StatusOr<ControllerStateRecord> state = store.GetControllerState(id, kAlice);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  EXPECT_EQ(Bits(state->adaptation), Bits(next.adaptation));
}

}  // namespace drc::store::testing
