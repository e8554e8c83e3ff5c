#pragma once

// Test-only: a throwaway PostgreSQL server for the store's tests, made with
// the Debian binaries (initdb, pg_ctl of /usr/lib/postgresql/<version>/bin)
// in a temporary directory, listening on 127.0.0.1 at a free port with
// trust authentication for the user drc; and a raw libpq session for
// looking at a database behind the store's back.
//
// initdb and pg_ctl refuse to run as root; as root they run as the
// postgres user (runuser), which then owns the directory. Every wait is
// bounded (pg_ctl -t 30; other commands are killed after two minutes), and
// a watchdog process stops the server and removes the directory when the
// test process dies without doing so itself (a crash, SIGKILL), so that no
// postmaster outlives its test.

#include <fcntl.h>
#include <libpq-fe.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace drc::store::testing {

/// A raw libpq session (text results), independent of the store's code.
class RawPostgres {
 public:
  /// Connects to `url`; a failure adds a test failure (ok() is false).
  explicit RawPostgres(const std::string& url) : connection_(PQconnectdb(url.c_str())) {
    if (PQstatus(connection_) != CONNECTION_OK) {
      ADD_FAILURE() << "raw connect to " << url << ": " << PQerrorMessage(connection_);
    }
    PQsetNoticeProcessor(connection_, [](void*, const char*) {}, nullptr);
  }
  RawPostgres(const RawPostgres&) = delete;
  RawPostgres& operator=(const RawPostgres&) = delete;
  ~RawPostgres() { PQfinish(connection_); }

  bool ok() const { return PQstatus(connection_) == CONNECTION_OK; }

  /// Runs `sql` (any number of statements) and returns the first column of
  /// the first row of the last one as text ("" when it has no row); a
  /// failure adds a test failure and returns "".
  std::string Query(const std::string& sql) {
    std::string value;
    (void)Run(sql, &value);
    return value;
  }

  /// Runs `sql` (any number of statements); false, with a test failure,
  /// when it fails.
  bool Execute(const std::string& sql) { return Run(sql, nullptr); }

 private:
  bool Run(const std::string& sql, std::string* value) {
    PGresult* result = PQexec(connection_, sql.c_str());
    const ExecStatusType status = PQresultStatus(result);
    const bool ran = status == PGRES_TUPLES_OK || status == PGRES_COMMAND_OK;
    if (!ran) ADD_FAILURE() << "raw query " << sql << ": " << PQerrorMessage(connection_);
    if (value != nullptr && status == PGRES_TUPLES_OK && PQntuples(result) > 0 && PQnfields(result) > 0) {
      *value = PQgetvalue(result, 0, 0);
    }
    PQclear(result);
    return ran;
  }

  PGconn* connection_;
};

/// What kind of server PostgresTestServer::Create makes.
struct PostgresTestServerOptions {
  /// fsync and full_page_writes stay on (for durability tests); off, the
  /// server is faster and a crash of the machine may lose what it wrote.
  bool durable = false;
};

/// One server in a temporary directory, stopped (-m immediate) and removed
/// when destroyed.
class PostgresTestServer {
 public:
  /// The directory of initdb and pg_ctl (the newest installed version), or
  /// "" when PostgreSQL's server binaries are not installed.
  static std::string BinaryDirectory() {
    std::error_code error;
    std::vector<std::filesystem::path> found;
    for (const auto& entry : std::filesystem::directory_iterator("/usr/lib/postgresql", error)) {
      if (std::filesystem::exists(entry.path() / "bin" / "initdb") &&
          std::filesystem::exists(entry.path() / "bin" / "pg_ctl")) {
        found.push_back(entry.path() / "bin");
      }
    }
    if (found.empty()) return "";
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
      return std::stoi(a.parent_path().filename().string()) < std::stoi(b.parent_path().filename().string());
    });
    return found.back().string();
  }

  /// Makes and starts a server; null with `*failure` set when that fails.
  static std::unique_ptr<PostgresTestServer> Create(const PostgresTestServerOptions& options, std::string* failure) {
    const std::string binaries = BinaryDirectory();
    if (binaries.empty()) {
      *failure = "PostgreSQL's server binaries (initdb, pg_ctl) are not installed under /usr/lib/postgresql";
      return nullptr;
    }
    std::unique_ptr<PostgresTestServer> server(new PostgresTestServer(binaries));
    *failure = server->Initialize(options);
    if (!failure->empty()) return nullptr;
    return server;
  }

  PostgresTestServer(const PostgresTestServer&) = delete;
  PostgresTestServer& operator=(const PostgresTestServer&) = delete;

  ~PostgresTestServer() {
    if (!data_dir_.empty()) (void)PgCtl({"-m", "immediate", "stop"});
    std::error_code ignored;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ignored);
    if (watchdog_pipe_ >= 0) ::close(watchdog_pipe_);
    // The watchdog finds the server stopped and the directory gone, and
    // exits at once.
    if (watchdog_ > 0) WaitFor(watchdog_, std::chrono::seconds(30));
  }

  /// The port the server listens on (127.0.0.1).
  int port() const { return port_; }

  /// The libpq URL of `database` on this server, as user drc.
  std::string url(const std::string& database) const {
    return "postgresql://drc@127.0.0.1:" + std::to_string(port_) + "/" + database;
  }

  /// Creates the empty database `name` (a plain identifier); false, with a
  /// test failure, when that fails.
  bool CreateDatabase(const std::string& name) {
    RawPostgres admin(url("postgres"));
    return admin.ok() && admin.Execute("CREATE DATABASE " + name);
  }

  /// Drops database `name`, ending its sessions first.
  bool DropDatabase(const std::string& name) {
    RawPostgres admin(url("postgres"));
    return admin.ok() && admin.Execute("DROP DATABASE IF EXISTS " + name + " WITH (FORCE)");
  }

  /// pg_ctl restart -m fast: every session ends (their clients see the
  /// connection lost), the server comes back on the same port.
  bool Restart() { return PgCtl({"-m", "fast", "-l", log_file_, "restart"}); }
  /// pg_ctl stop -m fast.
  bool Stop() { return PgCtl({"-m", "fast", "stop"}); }
  /// pg_ctl start (after Stop).
  bool Start() { return PgCtl({"-l", log_file_, "start"}); }

  /// The server's log so far (for failure messages).
  std::string Log() const {
    std::ifstream in(log_file_);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  explicit PostgresTestServer(std::string binaries) : binaries_(std::move(binaries)) {}

  // Sets everything up; "" on success, else why not.
  std::string Initialize(const PostgresTestServerOptions& options) {
    std::string pattern = ::testing::TempDir() + "drc_pg_XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) return "mkdtemp failed for " + pattern;
    dir_ = pattern;
    log_file_ = dir_ + "/server.log";
    if (geteuid() == 0) {
      const passwd* postgres = getpwnam("postgres");
      if (postgres == nullptr) return "running as root, and there is no postgres user to run initdb as";
      if (::chown(dir_.c_str(), postgres->pw_uid, postgres->pw_gid) != 0) return "cannot chown " + dir_;
      as_postgres_ = true;
    }
    StartWatchdog();
    const std::string data_dir = dir_ + "/data";
    std::vector<std::string> initdb = {binaries_ + "/initdb", "-D", data_dir, "-A", "trust", "-U", "drc",
                                       "-E", "UTF8", "--locale=C"};
    if (!options.durable) initdb.push_back("--no-sync");
    if (!Run(initdb, dir_ + "/initdb.log", std::chrono::minutes(2))) {
      return "initdb failed: " + ReadFile(dir_ + "/initdb.log");
    }
    data_dir_ = data_dir;
    for (int attempt = 0; attempt < 5; ++attempt) {
      port_ = FreePort();
      if (port_ <= 0) return "no free port on 127.0.0.1";
      std::ofstream conf(data_dir_ + "/postgresql.auto.conf", std::ios::trunc);
      conf << "listen_addresses = '127.0.0.1'\n"
           << "port = " << port_ << "\n"
           << "unix_socket_directories = '" << dir_ << "'\n"
           << "max_connections = 200\n"
           << "shared_buffers = 16MB\n"
           << "dynamic_shared_memory_type = mmap\n";
      if (!options.durable) conf << "fsync = off\nfull_page_writes = off\n";
      conf.close();
      if (as_postgres_) {
        const passwd* postgres = getpwnam("postgres");
        (void)::chown((data_dir_ + "/postgresql.auto.conf").c_str(), postgres->pw_uid, postgres->pw_gid);
      }
      if (Start()) return "";
    }
    return "the server did not start: " + Log();
  }

  // A port nobody listens on now (bound to port 0, then released).
  static int FreePort() {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return -1;
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = 0;
    socklen_t length = sizeof address;
    int port = -1;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
      port = ntohs(address.sin_port);
    }
    ::close(fd);
    return port;
  }

  static std::string ReadFile(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

  bool PgCtl(std::vector<std::string> arguments) {
    std::vector<std::string> command = {binaries_ + "/pg_ctl", "-D", data_dir_, "-w", "-t", "30"};
    command.insert(command.end(), arguments.begin(), arguments.end());
    return Run(command, dir_ + "/pg_ctl.log", std::chrono::seconds(60));
  }

  // Waits for `pid` at most `limit`, then kills it; true when it exited 0.
  static bool WaitFor(pid_t pid, std::chrono::milliseconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    int status = 0;
    while (true) {
      const pid_t done = ::waitpid(pid, &status, WNOHANG);
      if (done == pid) return WIFEXITED(status) && WEXITSTATUS(status) == 0;
      if (done < 0) return false;
      if (std::chrono::steady_clock::now() >= deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  // Runs `command` (as postgres when root), its output appended to `log`.
  bool Run(std::vector<std::string> command, const std::string& log, std::chrono::milliseconds limit) {
    if (as_postgres_) command.insert(command.begin(), {"runuser", "-u", "postgres", "--"});
    std::vector<char*> argv;
    for (std::string& argument : command) argv.push_back(argument.data());
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) return false;
    if (pid == 0) {
      // Only async-signal-safe calls between fork and exec.
      const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0666);
      if (out >= 0) {
        ::dup2(out, 1);
        ::dup2(out, 2);
      }
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
    return WaitFor(pid, limit);
  }

  // Forks the watchdog: a shell in its own session that waits for the end
  // of a pipe only this process writes to, then stops the server and
  // removes the directory (nothing left to do after the destructor).
  void StartWatchdog() {
    int pipe_ends[2];
    if (::pipe2(pipe_ends, O_CLOEXEC) != 0) return;
    const std::string runner = as_postgres_ ? "runuser -u postgres -- " : "";
    std::string script = "cat >/dev/null; " + runner + binaries_ + "/pg_ctl -D " + dir_ +
                         "/data -m immediate -w -t 30 stop >/dev/null 2>&1; rm -rf " + dir_;
    const char* argv[] = {"/bin/sh", "-c", script.c_str(), nullptr};
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(pipe_ends[0]);
      ::close(pipe_ends[1]);
      return;
    }
    if (pid == 0) {
      ::setsid();
      ::dup2(pipe_ends[0], 0);
      const int null = ::open("/dev/null", O_WRONLY);
      if (null >= 0) {
        ::dup2(null, 1);
        ::dup2(null, 2);
      }
      ::execv(argv[0], const_cast<char* const*>(argv));
      ::_exit(127);
    }
    ::close(pipe_ends[0]);
    watchdog_pipe_ = pipe_ends[1];
    watchdog_ = pid;
  }

  const std::string binaries_;
  std::string dir_;
  std::string data_dir_;
  std::string log_file_;
  bool as_postgres_ = false;
  int port_ = -1;
  int watchdog_pipe_ = -1;
  pid_t watchdog_ = -1;
};

/// Skips the current test (outside CI) or fails it (with CI=true in the
/// environment, where a missing PostgreSQL is a broken setup) for `why`.
/// For SetUp and test bodies.
inline void SkipOrFailWithoutPostgres(const std::string& why) {
  const char* ci = std::getenv("CI");
  if (ci != nullptr && std::string(ci) == "true") {
    ADD_FAILURE() << why;
    return;
  }
  GTEST_SKIP() << why;
}

/// The server shared by the tests of this test binary, started on first
/// use (fsync off); null after SkipOrFailWithoutPostgres when the binaries
/// are missing, or a test failure when it does not start.
inline PostgresTestServer* SharedPostgresServer() {
  static std::string failure;
  static bool binaries_missing = PostgresTestServer::BinaryDirectory().empty();
  static std::unique_ptr<PostgresTestServer> server =
      binaries_missing ? nullptr : PostgresTestServer::Create(PostgresTestServerOptions{}, &failure);
  if (binaries_missing) {
    SkipOrFailWithoutPostgres("PostgreSQL's server binaries are not installed under /usr/lib/postgresql");
  } else if (server == nullptr) {
    ADD_FAILURE() << "the test PostgreSQL server did not start: " << failure;
  }
  return server.get();
}

/// A database name not used before in this process: drc_test_<pid>_<n>.
inline std::string FreshDatabaseName() {
  static std::atomic<int> next{0};
  return "drc_test_" + std::to_string(::getpid()) + "_" + std::to_string(next.fetch_add(1));
}

}  // namespace drc::store::testing
