#include "bench/drcd_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

// After the project's headers: httplib pulls in <resolv.h>, whose `_res`
// macro breaks Eigen if Eigen comes later.
#include <httplib.h>

extern char** environ;

namespace drc::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::string ErrnoText(int error) { return std::strerror(error); }

// The tail of `path`, at most `max_bytes`.
std::string ReadTail(const std::string& path, size_t max_bytes) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return "";
  file.seekg(0, std::ios::end);
  const std::streamoff size = file.tellg();
  const std::streamoff start = size > static_cast<std::streamoff>(max_bytes) ? size - static_cast<std::streamoff>(max_bytes) : 0;
  file.seekg(start);
  std::ostringstream out;
  out << file.rdbuf();
  return out.str();
}

std::string WithLog(const std::string& message, const std::string& log_path) {
  std::string tail = ReadTail(log_path, 4000);
  if (tail.empty()) return message + " (drcd's log " + log_path + " is empty)";
  return message + "; the end of drcd's log (" + log_path + "):\n" + tail;
}

// The port of drcd's "listening on HOST:PORT, ..." line, 0 while absent.
int ParseListeningPort(const std::string& log) {
  static constexpr std::string_view kMarker = "listening on ";
  const size_t at = log.find(kMarker);
  if (at == std::string::npos) return 0;
  const size_t begin = at + kMarker.size();
  const size_t end = log.find_first_of(", \n", begin);
  if (end == std::string::npos) return 0;  // the line is not complete yet
  const std::string address = log.substr(begin, end - begin);
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon + 1 == address.size()) return 0;
  int port = 0;
  for (size_t i = colon + 1; i < address.size(); ++i) {
    if (address[i] < '0' || address[i] > '9') return 0;
    port = port * 10 + (address[i] - '0');
    if (port > 65535) return 0;
  }
  return port;
}

std::string DescribeWaitStatus(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "ended with wait status " + std::to_string(status);
}

// In the child between fork and exec: only async-signal-safe calls.
void CloseFromFour() {
#ifdef SYS_close_range
  if (syscall(SYS_close_range, 4u, ~0u, 0u) == 0) return;
#endif
  const long limit = sysconf(_SC_OPEN_MAX);
  for (long fd = 4; fd < (limit > 0 && limit < 65536 ? limit : 65536); ++fd) close(static_cast<int>(fd));
}

}  // namespace

DrcdProcess::DrcdProcess(DrcdProcessOptions options, std::string scratch_dir, pid_t pid)
    : options_(std::move(options)), scratch_dir_(std::move(scratch_dir)), host_(options_.listen_host), pid_(pid) {}

DrcdProcess::~DrcdProcess() { (void)Stop(); }

StatusOr<std::unique_ptr<DrcdProcess>> DrcdProcess::Start(const DrcdProcessOptions& options) {
  if (options.executable.empty()) return Status::Invalid("executable", "no drcd binary given");
  if (access(options.executable.c_str(), X_OK) != 0) {
    return Status::Invalid("executable", options.executable + " is not executable: " + ErrnoText(errno));
  }

  std::string parent = options.scratch_parent;
  if (parent.empty()) {
    const char* tmpdir = std::getenv("TMPDIR");
    parent = tmpdir != nullptr && *tmpdir != '\0' ? tmpdir : "/tmp";
  }
  std::string pattern = parent + "/drcd-bench-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    return Status(StatusCode::kInternal, "cannot make a directory like " + pattern + ": " + ErrnoText(errno));
  }
  const std::string scratch = pattern;
  auto remove_scratch = [&] {
    if (options.keep_scratch_dir) return;
    std::error_code ignored;
    std::filesystem::remove_all(scratch, ignored);
  };
  const std::string data_dir = scratch + "/data";
  const std::string log_path = scratch + "/drcd.log";

  // Everything the child needs is built before fork.
  std::vector<std::string> arguments = {options.executable,
                                        "--listen",
                                        options.listen_host + ":0",
                                        "--data-dir",
                                        data_dir,
                                        "--workers",
                                        std::to_string(options.workers)};
  arguments.insert(arguments.end(), options.extra_arguments.begin(), options.extra_arguments.end());
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);

  std::vector<std::string> environment;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    const std::string_view text(*entry);
    bool replaced = false;
    for (const auto& [name, value] : options.environment) {
      replaced = replaced || (text.size() > name.size() && text.substr(0, name.size()) == name && text[name.size()] == '=');
    }
    if (!replaced) environment.emplace_back(text);
  }
  for (const auto& [name, value] : options.environment) environment.push_back(name + "=" + value);
  std::vector<char*> envp;
  for (std::string& entry : environment) envp.push_back(entry.data());
  envp.push_back(nullptr);

  const int log_fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  const int null_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
  int exec_pipe[2] = {-1, -1};
  if (log_fd < 0 || null_fd < 0 || pipe2(exec_pipe, O_CLOEXEC) != 0) {
    const int error = errno;
    for (int fd : {log_fd, null_fd, exec_pipe[0], exec_pipe[1]}) {
      if (fd >= 0) close(fd);
    }
    remove_scratch();
    return Status(StatusCode::kInternal, "cannot set up drcd's files in " + scratch + ": " + ErrnoText(error));
  }

  const pid_t pid = fork();
  if (pid == 0) {
    // The child: stdin from /dev/null, stdout and stderr to the log, no
    // other inherited descriptors (a parent's HTTP sockets would otherwise
    // stay open in drcd), fd 3 the close-on-exec report pipe that carries
    // errno back if exec fails.
    // Signals the parent's thread blocked would stay blocked across exec.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    if (dup2(null_fd, 0) < 0 || dup2(log_fd, 1) < 0 || dup2(log_fd, 2) < 0 || dup2(exec_pipe[1], 3) < 0) _exit(126);
    CloseFromFour();
    if (fcntl(3, F_SETFD, FD_CLOEXEC) != 0) _exit(126);
    execve(argv[0], argv.data(), envp.data());
    const int error = errno;
    (void)!write(3, &error, sizeof(error));
    _exit(127);
  }
  const int fork_error = errno;
  close(log_fd);
  close(null_fd);
  close(exec_pipe[1]);
  if (pid < 0) {
    close(exec_pipe[0]);
    remove_scratch();
    return Status(StatusCode::kInternal, "cannot fork drcd: " + ErrnoText(fork_error));
  }
  // EOF: exec succeeded (the pipe closed with it); an int: exec's errno.
  int exec_error = 0;
  ssize_t got = 0;
  do {
    got = read(exec_pipe[0], &exec_error, sizeof(exec_error));
  } while (got < 0 && errno == EINTR);
  close(exec_pipe[0]);
  if (got != 0) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    remove_scratch();
    return Status(StatusCode::kInternal, "cannot exec " + options.executable + ": " +
                                             (got == sizeof(exec_error) ? ErrnoText(exec_error) : "setup failed"));
  }

  std::unique_ptr<DrcdProcess> process(new DrcdProcess(options, scratch, pid));
  auto fail = [&process](const std::string& message) -> Status {
    Status failure(StatusCode::kUnavailable, WithLog(message, process->log_path()));
    process->options_.stop_timeout = std::chrono::milliseconds(2000);
    (void)process->Stop();
    return failure;
  };

  const Clock::time_point deadline = Clock::now() + options.start_timeout;
  while (process->port_ == 0) {
    if (process->Reap()) {
      return fail(options.executable + " " + DescribeWaitStatus(process->wait_status_) + " before listening");
    }
    process->port_ = ParseListeningPort(ReadTail(log_path, 1 << 20));
    if (process->port_ != 0) break;
    if (Clock::now() > deadline) return fail("drcd did not log \"listening on\" within the start timeout");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  httplib::Client client(process->host_, process->port_);
  client.set_connection_timeout(std::chrono::seconds(1));
  client.set_read_timeout(std::chrono::seconds(2));
  std::string last_answer = "no answer";
  while (true) {
    if (process->Reap()) {
      return fail("drcd " + DescribeWaitStatus(process->wait_status_) + " before /readyz answered 200");
    }
    httplib::Result ready = client.Get("/readyz");
    if (ready && ready->status == 200) break;
    last_answer = ready ? "HTTP " + std::to_string(ready->status) + " " + ready->body
                        : "error " + httplib::to_string(ready.error());
    if (Clock::now() > deadline) return fail("GET /readyz never answered 200 (last: " + last_answer + ")");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return process;
}

bool DrcdProcess::Reap() {
  if (exited_) return true;
  if (pid_ <= 0) return false;
  int status = 0;
  const pid_t done = waitpid(pid_, &status, WNOHANG);
  if (done == pid_ || (done < 0 && errno == ECHILD)) {
    exited_ = true;
    wait_status_ = done == pid_ ? status : 0;
  }
  return exited_;
}

bool DrcdProcess::Running() { return !Reap(); }

Status DrcdProcess::Stop() {
  if (stopped_) return stop_result_;
  stopped_ = true;
  bool killed = false;
  if (!Reap()) {
    kill(pid_, SIGTERM);
    const Clock::time_point deadline = Clock::now() + options_.stop_timeout;
    while (!Reap() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!exited_) {
      killed = true;
      kill(pid_, SIGKILL);
      int status = 0;
      while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
      exited_ = true;
      wait_status_ = status;
    }
  }
  if (killed) {
    stop_result_ = Status(StatusCode::kDeadlineExceeded,
                          WithLog("drcd did not exit within the stop timeout after SIGTERM and was killed", log_path()));
  } else if (!WIFEXITED(wait_status_) || WEXITSTATUS(wait_status_) != 0) {
    stop_result_ = Status(StatusCode::kInternal, WithLog("drcd " + DescribeWaitStatus(wait_status_), log_path()));
  }
  if (!options_.keep_scratch_dir) {
    std::error_code error;
    std::filesystem::remove_all(scratch_dir_, error);
    if (error && stop_result_.ok()) {
      stop_result_ = Status(StatusCode::kInternal, "cannot remove " + scratch_dir_ + ": " + error.message());
    }
  }
  return stop_result_;
}

std::string DrcdProcess::ReadLog(size_t max_bytes) const { return ReadTail(log_path(), max_bytes); }

size_t DrcdProcess::LogSize() const {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(log_path(), error);
  return error ? 0 : static_cast<size_t>(size);
}

std::string DrcdProcess::ReadLogFrom(size_t offset) const {
  std::ifstream file(log_path(), std::ios::binary);
  if (!file) return "";
  file.seekg(static_cast<std::streamoff>(offset));
  if (!file) return "";
  std::ostringstream out;
  out << file.rdbuf();
  return out.str();
}

}  // namespace drc::bench
