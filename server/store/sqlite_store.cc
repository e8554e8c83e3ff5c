// SqliteStore: opening the data dir (lock, WAL, durability pragmas, migration,
// prepared statements) and closing it. The other methods are in
// sqlite_store_controllers.cc, sqlite_store_experiments.cc and
// sqlite_store_claims.cc.
#include "server/store/sqlite_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <new>
#include <utility>

#include "server/store/data_dir_lock.h"
#include "server/store/sqlite_handle.h"
#include "server/store/sqlite_store_internal.h"
#include "server/store/sqlite_store_schema.h"

namespace drc::store {
namespace {

// How long a statement waits for a lock held by another connection. Only
// outside tools (sqlite3 CLI, backups) can hold one, since DataDirLock keeps
// other stores away; waiting a little beats failing a step.
constexpr int kBusyTimeoutMs = 5000;

// Prefixes a failure about the database file with its path, so that an
// operator reading the log knows which file to look at.
Status AboutFile(const Status& status, const std::string& path) {
  if (status.ok()) return status;
  return Status(status.code(), "store " + path + ": " + status.message(), status.field());
}

Status FsyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Status(StatusCode::kInternal, "cannot open data dir " + dir + ": " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int fsync_errno = errno;
  ::close(fd);
  if (rc != 0) {
    return Status(StatusCode::kInternal, "cannot fsync data dir " + dir + ": " + std::strerror(fsync_errno));
  }
  return Status();
}

}  // namespace

// ---- Open / close ---------------------------------------------------------------

SqliteStore::SqliteStore(std::string data_dir, std::unique_ptr<DataDirLock> lock, std::unique_ptr<SqliteDatabase> db,
                         std::unique_ptr<PreparedStatements> statements)
    : data_dir_(std::move(data_dir)),
      lock_(std::move(lock)),
      db_(std::move(db)),
      statements_(std::move(statements)) {}

SqliteStore::~SqliteStore() = default;

StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& data_dir, const StoreOptions& options) {
  if (data_dir.empty()) return Status::Invalid("", "the data dir must not be empty");
  try {
    std::error_code error;
    std::filesystem::create_directories(data_dir, error);
    if (error) return Status(StatusCode::kInternal, "cannot create data dir " + data_dir + ": " + error.message());
    if (!std::filesystem::is_directory(data_dir, error)) {
      return Status(StatusCode::kInternal, "data dir " + data_dir + " is not a directory");
    }

    StatusOr<DataDirLock> lock = DataDirLock::Acquire(data_dir);
    if (!lock.ok()) return lock.status();

    const std::string path = data_dir + "/" + kDatabaseFileName;
    StatusOr<SqliteDatabase> opened = SqliteDatabase::Open(path);
    if (!opened.ok()) return AboutFile(opened.status(), path);
    auto db = std::make_unique<SqliteDatabase>(std::move(*opened));
    DRC_RETURN_IF_ERROR(AboutFile(db->SetBusyTimeout(kBusyTimeoutMs), path));

    // The first statement that reads the file: a non-SQLite file fails here
    // ("file is not a database").
    StatusOr<std::string> journal_mode = db->QueryText("PRAGMA journal_mode = WAL");
    if (!journal_mode.ok()) return AboutFile(journal_mode.status(), path);
    if (*journal_mode != "wal") {
      return Status(StatusCode::kInternal,
                    "store " + path + ": SQLite refused WAL mode (journal_mode is '" + *journal_mode +
                        "'; is the data dir on a network file system?)");
    }
    // FULL by default, not NORMAL: in WAL mode NORMAL already survives
    // kill -9 (the WAL is in the page cache), but it skips the fsync at each
    // commit, so after a power loss or kernel panic the last commits can
    // vanish. A step's answer is a promise the client acts on (it applies u
    // to its plant), so by default the commit is on the disk before the
    // answer leaves; FULL fsyncs the WAL at every commit. kProcess trades
    // that for a commit of tens of microseconds instead of milliseconds.
    const bool power = options.durability == Durability::kPower;
    DRC_RETURN_IF_ERROR(
        AboutFile(db->Execute(power ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL"), path));
    // Off by default in SQLite; the cascades from controllers to their state
    // and from experiments to their runs depend on it.
    DRC_RETURN_IF_ERROR(AboutFile(db->Execute("PRAGMA foreign_keys = ON"), path));
    for (const auto& [pragma, expected] :
         {std::pair{"PRAGMA synchronous", power ? "2" : "1"}, std::pair{"PRAGMA foreign_keys", "1"}}) {
      StatusOr<std::string> value = db->QueryText(pragma);
      if (!value.ok()) return AboutFile(value.status(), path);
      if (*value != expected) {
        return Status(StatusCode::kInternal, "store " + path + ": " + pragma + " is " + *value + ", not " + expected);
      }
    }

    if (options.max_database_bytes < 0) return Status::Invalid("/max_database_bytes", "must be >= 0");
    if (options.max_database_bytes > 0) {
      StatusOr<std::string> page_size = db->QueryText("PRAGMA page_size");
      if (!page_size.ok()) return AboutFile(page_size.status(), path);
      const std::int64_t pages = std::max<std::int64_t>(1, options.max_database_bytes / std::stoll(*page_size));
      const std::string limit = "PRAGMA max_page_count = " + std::to_string(pages);
      DRC_RETURN_IF_ERROR(AboutFile(db->Execute(limit.c_str()), path));
    }

    DRC_RETURN_IF_ERROR(AboutFile(MigrateToLatest(*db), path));
    // A new database file (and its -wal) is a new directory entry; without
    // this a power loss right after the first open could lose the file.
    DRC_RETURN_IF_ERROR(FsyncDirectory(data_dir));

    auto statements = std::make_unique<PreparedStatements>();
    DRC_RETURN_IF_ERROR(AboutFile(PrepareAll(*db, *statements), path));
    return std::unique_ptr<SqliteStore>(new SqliteStore(data_dir, std::make_unique<DataDirLock>(std::move(*lock)), std::move(db),
                                            std::move(statements)));
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::kInternal, std::string("store open: ") + e.what());
  }
}

}  // namespace drc::store
