#include "server/pool/worker_process.h"

#include <fcntl.h>
#include <signal.h>
#include <string.h>  // sigabbrev_np (GNU)
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <thread>
#include <utility>

#include "server/pool/posix_util.h"
#include "server/pool/worker_loop.h"

namespace drc::pool {
namespace {

// Descriptors the child moves its keepers to before arranging 0 and 3, so
// that no dup2 target can clobber a descriptor still needed.
constexpr int kChildScratchFdFloor = 10;

void CloseIfOpen(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Closes every descriptor in [first, last] (inclusive). close_range where the
// kernel has it (5.9+), else one close per descriptor up to the limit.
// Async-signal-safe.
void CloseRange(unsigned first, unsigned last) {
  if (first > last) return;
  if (::close_range(first, last, 0) == 0) return;
  rlimit limit{};
  unsigned end = 65536;
  if (::getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    end = static_cast<unsigned>(std::min<rlim_t>(limit.rlim_cur, end));
  }
  for (unsigned fd = first; fd <= last && fd < end; ++fd) ::close(static_cast<int>(fd));
}

// Everything between fork and exec: only async-signal-safe calls, because
// the daemon is multithreaded and another thread may have held the malloc
// lock at the fork. Never returns; on failure reports errno on `error_fd`.
[[noreturn]] void BecomeWorker(char* const* argv, pid_t parent, int socket_fd, int null_fd, int error_fd,
                               std::uint64_t address_space_bytes) {
  auto fail = [&](int err) {
    // Best effort: if the pipe write fails, the parent sees an exit 127.
    [[maybe_unused]] const ssize_t ignored = ::write(error_fd, &err, sizeof err);
    ::_exit(127);
  };
  if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) fail(errno);
  // The parent may have died between fork and prctl; then the death signal
  // will never come, so check by hand.
  if (::getppid() != parent) ::_exit(127);
  ::setpgid(0, 0);

  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  for (int sig = 1; sig < NSIG; ++sig) {
    if (sig != SIGKILL && sig != SIGSTOP) ::sigaction(sig, &default_action, nullptr);  // EINVAL for glibc's own: fine
  }
  sigset_t none;
  ::sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);

  const int socket_copy = ::fcntl(socket_fd, F_DUPFD_CLOEXEC, kChildScratchFdFloor);
  const int null_copy = ::fcntl(null_fd, F_DUPFD_CLOEXEC, kChildScratchFdFloor);
  const int error_copy = ::fcntl(error_fd, F_DUPFD_CLOEXEC, kChildScratchFdFloor);
  if (socket_copy < 0 || null_copy < 0 || error_copy < 0) fail(errno);
  error_fd = error_copy;
  // dup2 never sets close-on-exec on its target, so fd 3 survives exec.
  if (::dup2(null_copy, STDIN_FILENO) < 0) fail(errno);
  if (::dup2(socket_copy, kWorkerFd) < 0) fail(errno);
  // Keep 0-3 and the (close-on-exec) error pipe, which exec itself closes.
  const unsigned first_closed = static_cast<unsigned>(kWorkerFd) + 1;
  CloseRange(first_closed, static_cast<unsigned>(error_fd) - 1);
  CloseRange(static_cast<unsigned>(error_fd) + 1, ~0U);

  if (address_space_bytes != 0) {
    const rlimit address_space{static_cast<rlim_t>(address_space_bytes), static_cast<rlim_t>(address_space_bytes)};
    if (::setrlimit(RLIMIT_AS, &address_space) != 0) fail(errno);
  }
  ::execv(argv[0], argv);
  fail(errno);
  ::_exit(127);  // not reached
}

}  // namespace

bool WorkerExit::Crashed() const { return known && WIFSIGNALED(wait_status) && !killed_by_pool; }

std::string WorkerExit::Describe() const {
  if (!known) return "ended (exit status unknown)";
  if (WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == kWorkerExitOutOfMemory) {
    return "ran out of memory (exit code " + std::to_string(kWorkerExitOutOfMemory) + ")";
  }
  if (WIFEXITED(wait_status)) return "exited (code " + std::to_string(WEXITSTATUS(wait_status)) + ")";
  if (WIFSIGNALED(wait_status)) {
    const int sig = WTERMSIG(wait_status);
    const char* abbrev = ::sigabbrev_np(sig);
    const std::string name = abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
    if (killed_by_pool && sig == SIGKILL) return "was killed by the pool (SIGKILL)";
    return "crashed (signal " + std::to_string(sig) + ", " + name + ")";
  }
  return "ended (wait status " + std::to_string(wait_status) + ")";
}

WorkerProcess::WorkerProcess(WorkerProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)), fd_(std::exchange(other.fd_, -1)) {}

WorkerProcess& WorkerProcess::operator=(WorkerProcess&& other) noexcept {
  if (this != &other) {
    Terminate(std::chrono::milliseconds(0));
    pid_ = std::exchange(other.pid_, -1);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

WorkerProcess::~WorkerProcess() { Terminate(std::chrono::milliseconds(0)); }

StatusOr<WorkerProcess> WorkerProcess::Spawn(const std::vector<std::string>& argv, std::uint64_t address_space_bytes) {
  if (argv.empty() || argv[0].find('/') == std::string::npos) {
    return Status(StatusCode::kInvalidArgument, "worker argv[0] must be a path containing '/'");
  }
  const std::string& program = argv[0];
  auto failed = [&](const char* step, int err) {
    return Status(StatusCode::kUnavailable, "cannot start worker " + program + ": " + step + ": " + ErrnoText(err));
  };

  // Built before the fork: the child may not allocate.
  std::vector<char*> child_argv;
  child_argv.reserve(argv.size() + 1);
  for (const std::string& arg : argv) child_argv.push_back(const_cast<char*>(arg.c_str()));
  child_argv.push_back(nullptr);

  int sockets[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0) return failed("socketpair", errno);
  int daemon_end = sockets[0];
  int worker_end = sockets[1];
  int exec_error[2] = {-1, -1};
  if (::pipe2(exec_error, O_CLOEXEC) != 0) {
    const int err = errno;
    CloseIfOpen(daemon_end);
    CloseIfOpen(worker_end);
    return failed("pipe2", err);
  }
  int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (null_fd < 0) {
    const int err = errno;
    CloseIfOpen(daemon_end);
    CloseIfOpen(worker_end);
    CloseIfOpen(exec_error[0]);
    CloseIfOpen(exec_error[1]);
    return failed("open /dev/null", err);
  }

  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) BecomeWorker(child_argv.data(), parent, worker_end, null_fd, exec_error[1], address_space_bytes);
  const int fork_errno = errno;
  CloseIfOpen(worker_end);
  CloseIfOpen(null_fd);
  CloseIfOpen(exec_error[1]);
  if (pid < 0) {
    CloseIfOpen(daemon_end);
    CloseIfOpen(exec_error[0]);
    return failed("fork", fork_errno);
  }

  // End of file on the pipe means exec closed it: the program is running.
  int child_errno = 0;
  ssize_t got = -1;
  do {
    got = ::read(exec_error[0], &child_errno, sizeof child_errno);
  } while (got < 0 && errno == EINTR);
  CloseIfOpen(exec_error[0]);
  WorkerProcess process(pid, daemon_end);
  if (got > 0) {
    process.Terminate(std::chrono::milliseconds(0));
    return failed("exec", child_errno);
  }
  const int flags = ::fcntl(daemon_end, F_GETFL);
  if (flags < 0 || ::fcntl(daemon_end, F_SETFL, flags | O_NONBLOCK) != 0) {
    const int err = errno;
    process.Terminate(std::chrono::milliseconds(0));
    return failed("fcntl O_NONBLOCK", err);
  }
  return process;
}

WorkerExit WorkerProcess::Terminate(std::chrono::milliseconds wait_for_exit) {
  CloseIfOpen(fd_);
  WorkerExit exit;
  if (pid_ <= 0) return exit;
  const pid_t pid = std::exchange(pid_, -1);

  auto reaped = [&](int options) {
    while (true) {
      const pid_t result = ::waitpid(pid, &exit.wait_status, options);
      if (result == pid) {
        exit.known = true;
        return true;
      }
      if (result == 0) return false;     // still running (WNOHANG)
      if (errno == EINTR) continue;
      return true;                       // ECHILD: someone else reaped it; status unknown
    }
  };

  // Poll with a growing sleep: a worker that saw end of stream exits within
  // a millisecond or two, and this runs only on the supervisor thread.
  const auto give_up = SaturatingAdd(Clock::now(), wait_for_exit);
  auto nap = std::chrono::microseconds(200);
  while (Clock::now() < give_up) {
    if (reaped(WNOHANG)) return exit;
    std::this_thread::sleep_for(std::min<Clock::duration>(nap, give_up - Clock::now()));
    nap = std::min(nap * 2, std::chrono::microseconds(10'000));
  }
  if (reaped(WNOHANG)) return exit;
  ::kill(pid, SIGKILL);
  exit.killed_by_pool = true;
  reaped(0);
  return exit;
}

}  // namespace drc::pool
