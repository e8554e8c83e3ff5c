#pragma once

// Starting, stopping and reaping one worker process. Internal to the pool
// (WorkerPool owns these); exposed in a header so that it can be tested.

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace drc::pool {

/// How a worker process ended, as reported by waitpid.
struct WorkerExit {
  /// False when waitpid could not report it (e.g. the daemon set SIGCHLD to
  /// SIG_IGN, so the kernel reaped the child itself).
  bool known = false;
  /// The raw waitpid status (WIFEXITED/WIFSIGNALED apply) when `known`.
  int wait_status = 0;
  /// True when the pool sent the SIGKILL (deadline, cancel, shutdown).
  bool killed_by_pool = false;

  /// True when it died of a signal the pool did not send: a crash.
  bool Crashed() const;
  /// "crashed (signal 6, SIGABRT)", "exited (code 1)", "ran out of memory
  /// (exit code 4)", "was killed by the pool (SIGKILL)", or "ended (exit
  /// status unknown)".
  std::string Describe() const;
};

/// One running worker: its pid and the daemon's end of its socket
/// (non-blocking, close-on-exec). Move-only; destroying a still-running one
/// kills and reaps it. Not thread-safe: owned by one supervisor thread.
class WorkerProcess {
 public:
  WorkerProcess() = default;
  WorkerProcess(WorkerProcess&& other) noexcept;
  WorkerProcess& operator=(WorkerProcess&& other) noexcept;
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;
  ~WorkerProcess();

  /// fork + exec of `argv` (argv[0] must be a path containing '/'; no PATH
  /// search, which is not async-signal-safe after fork). The child gets:
  /// the socket as fd 3 (without close-on-exec), stdin from /dev/null,
  /// stdout and stderr inherited, every other descriptor closed
  /// (close_range) so the daemon's store, data-dir lock and client sockets
  /// never leak; an empty signal mask and default dispositions; its own
  /// process group (a terminal's Ctrl-C reaches only drcd, which then shuts
  /// the pool down in order); PR_SET_PDEATHSIG = SIGKILL, so it dies when
  /// the *calling thread* ends (keep the thread alive as long as the
  /// worker), with a getppid() check for a parent that died before the
  /// prctl; the inherited environment; and, when `address_space_bytes` is
  /// not 0, that as its RLIMIT_AS (soft and hard), so a job that allocates
  /// past it gets std::bad_alloc (or ENOMEM) instead of the machine's memory.
  ///
  /// Returns once exec has succeeded (a close-on-exec pipe reports the
  /// child's exec errno). kUnavailable naming argv[0] and the errno when
  /// the socket, the fork or the exec fails. Does not wait for the worker's
  /// hello: that is the caller's job. Thread-safe (touches no shared state).
  static StatusOr<WorkerProcess> Spawn(const std::vector<std::string>& argv, std::uint64_t address_space_bytes = 0);

  /// The child's pid, or -1 after Terminate.
  pid_t pid() const { return pid_; }
  /// The daemon's socket end, or -1 after Terminate.
  int fd() const { return fd_; }
  /// True until Terminate.
  bool running() const { return pid_ > 0; }

  /// Ends the worker and reaps it: closes the socket (a worker in its loop
  /// sees end of stream and exits 0), waits up to `wait_for_exit` for it to
  /// exit by itself, then SIGKILLs it and waits. Zero means kill at once.
  /// Blocks the caller for at most `wait_for_exit` plus the kernel's time to
  /// deliver SIGKILL. Idempotent (a second call returns an unknown exit).
  WorkerExit Terminate(std::chrono::milliseconds wait_for_exit);

 private:
  WorkerProcess(pid_t pid, int fd) : pid_(pid), fd_(fd) {}

  pid_t pid_ = -1;
  int fd_ = -1;
};

}  // namespace drc::pool
