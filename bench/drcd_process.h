#pragma once

// A drcd daemon as a child process of a benchmark (or any other harness that
// wants a real daemon on loopback): started on a free port with a fresh,
// private data directory, ready when Start returns, gone when the object is.
//
//   DrcdProcessOptions options;
//   options.executable = DRC_DRCD_PATH;
//   options.workers = 1;
//   StatusOr<std::unique_ptr<DrcdProcess>> drcd = DrcdProcess::Start(options);
//   if (!drcd.ok()) ... drcd.status().message() says why, with drcd's log ...
//   httplib::Client client((*drcd)->host(), (*drcd)->port());
//
// Single-threaded use: one thread starts, queries and stops a DrcdProcess
// (any number of threads may talk HTTP to the daemon meanwhile). Nothing here
// throws; every failure is a Status.

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"

namespace drc::bench {

/// How to start drcd. Plain value; only `executable` is required.
struct DrcdProcessOptions {
  /// Path of the drcd binary (e.g. the build's $<TARGET_FILE:drcd>).
  std::string executable;
  /// --listen host; the port is always 0 (drcd picks a free one and logs it).
  /// Without --tokens in `extra_arguments` drcd accepts loopback only.
  std::string listen_host = "127.0.0.1";
  /// --workers: solver worker processes (drcd accepts 1 or 2).
  int workers = 2;
  /// Where the private directory is made (mkdtemp of
  /// "<parent>/drcd-bench-XXXXXX"); it holds the data dir "data" and drcd's
  /// log "drcd.log". Empty: $TMPDIR, else /tmp. Put it on a tmpfs
  /// ("/dev/shm") to take fsync out of the store's writes.
  std::string scratch_parent;
  /// Appended after the flags above (--listen, --data-dir, --workers), e.g.
  /// {"--queue", "8"} or {"--tokens", path}; a later flag wins in drcd.
  std::vector<std::string> extra_arguments;
  /// Set in the child's environment on top of (replacing) the parent's,
  /// e.g. {"DRCD_HTTP_THREADS", "4"}. The parent's DRCD_* variables are
  /// inherited otherwise; the flags above override them anyway.
  std::vector<std::pair<std::string, std::string>> environment;
  /// How long Start waits for the "listening on" line and then for
  /// GET /readyz to answer 200.
  std::chrono::milliseconds start_timeout{30000};
  /// How long Stop waits after SIGTERM before SIGKILL. drcd's own grace for
  /// running work is 10 s by default (--shutdown-grace-ms).
  std::chrono::milliseconds stop_timeout{15000};
  /// Leave the private directory behind on Stop (to inspect the store or
  /// the log); its path is scratch_dir().
  bool keep_scratch_dir = false;
};

/// One running drcd child. Owns the process and its private directory:
/// Stop, or the destructor, ends the process (SIGTERM, then SIGKILL after
/// stop_timeout) and removes the directory. Not copyable or movable (hold it
/// by unique_ptr). If the owning program dies without running the destructor
/// (SIGKILL, abort) the child is left running and must be killed by hand: the
/// log in scratch_dir() names its port.
class DrcdProcess {
 public:
  /// Makes the private directory, starts `options.executable --listen
  /// HOST:0 --data-dir DIR/data --workers N EXTRA...` with stdin from
  /// /dev/null and stdout and stderr appended to DIR/drcd.log, reads the port
  /// from drcd's line "listening on HOST:PORT", then polls GET /readyz until
  /// it answers 200. Fails (and cleans up: the child is killed, the directory
  /// removed unless keep_scratch_dir) when the binary cannot be started, the
  /// child exits early, or start_timeout passes; the message then ends with
  /// the tail of drcd's log.
  static StatusOr<std::unique_ptr<DrcdProcess>> Start(const DrcdProcessOptions& options);

  /// Stop() with its result discarded.
  ~DrcdProcess();
  DrcdProcess(const DrcdProcess&) = delete;
  DrcdProcess& operator=(const DrcdProcess&) = delete;

  /// Sends SIGTERM, waits up to stop_timeout for the exit (then SIGKILL and
  /// waits again), and removes the private directory. OK when drcd exited
  /// with status 0; otherwise says how it ended (the directory is removed
  /// either way unless keep_scratch_dir). Idempotent: a second call returns
  /// the first call's result.
  Status Stop();

  /// Whether the child is still running (reaps it if it has exited on its
  /// own; Stop then reports how it ended).
  bool Running();

  /// The address to connect to: `listen_host` and the port drcd picked.
  const std::string& host() const { return host_; }
  int port() const { return port_; }
  /// "http://HOST:PORT".
  std::string base_url() const { return "http://" + host_ + ":" + std::to_string(port_); }
  /// The child's process id (drcd itself; its workers are its children).
  pid_t pid() const { return pid_; }
  /// The private directory, its "data" subdirectory (drcd's --data-dir) and
  /// drcd's log file. Removed by Stop unless keep_scratch_dir.
  const std::string& scratch_dir() const { return scratch_dir_; }
  std::string data_dir() const { return scratch_dir_ + "/data"; }
  std::string log_path() const { return scratch_dir_ + "/drcd.log"; }
  /// drcd's log so far (stdout and stderr), or its last `max_bytes`.
  std::string ReadLog(size_t max_bytes = 1 << 20) const;
  /// The log's size in bytes now, and what was appended from `offset` on:
  /// drcd logs one JSON line per request (route, status, duration_ms), so
  /// LogSize before and ReadLogFrom after a run give that run's requests.
  /// A request's line is written when its answer is, so the very last one
  /// may still be missing right after the client saw the answer.
  size_t LogSize() const;
  std::string ReadLogFrom(size_t offset) const;

 private:
  DrcdProcess(DrcdProcessOptions options, std::string scratch_dir, pid_t pid);
  /// waitpid without blocking; records the end and returns true once exited.
  bool Reap();

  DrcdProcessOptions options_;
  std::string scratch_dir_;
  std::string host_;
  int port_ = 0;
  pid_t pid_ = -1;
  bool exited_ = false;      ///< reaped; wait_status_ is valid
  int wait_status_ = 0;      ///< from waitpid
  bool stopped_ = false;     ///< Stop has run; stop_result_ is valid
  Status stop_result_;
};

}  // namespace drc::bench
