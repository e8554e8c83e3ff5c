// A pool worker for the pool's tests: RunWorkerLoop with a handler that
// understands tiny commands instead of solver requests.
//
//   echo:TEXT    -> ok, TEXT
//   sleep:MS     -> sleeps MS in 2 ms slices, stopping at the job deadline
//                   with kDeadlineExceeded (a well-behaved solver)
//   hang:MS      -> sleeps MS ignoring the deadline (the pool must kill it)
//   span:MS      -> sleeps MS, returns "<start_ns> <end_ns> <pid>" (CLOCK_MONOTONIC)
//   crash        -> abort()
//   exit:CODE    -> _exit(CODE) mid-job
//   throw        -> throws std::runtime_error (the loop turns it into kInternal)
//   fail:TEXT    -> kInvalidArgument with message TEXT at field "/x"
//   pid          -> ok, getpid()
//   fds          -> ok, the open descriptors, space-separated
//   big:BYTES    -> ok, BYTES 'x' characters (beyond the frame limit: refused)
//   alloc:MIB    -> allocates and touches MIB MiB, ok "allocated" (past the
//                   pool's RLIMIT_AS: std::bad_alloc, the loop exits)

#include <dirent.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <ctime>
#include <stdexcept>
#include <string>
#include <thread>

#include "server/pool/worker_loop.h"

namespace {

using drc::Status;
using drc::StatusCode;
using drc::pool::WorkerJob;
using drc::pool::WorkerReply;

long long MonotonicNs() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<long long>(now.tv_sec) * 1'000'000'000LL + now.tv_nsec;
}

std::string OpenFds() {
  std::string fds;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return "?";
  const int own = dirfd(dir);
  while (dirent* entry = readdir(dir)) {
    if (entry->d_name[0] == '.') continue;
    if (std::atoi(entry->d_name) == own) continue;
    if (!fds.empty()) fds += ' ';
    fds += entry->d_name;
  }
  closedir(dir);
  return fds;
}

WorkerReply Handle(const WorkerJob& job) {
  const std::string& command = job.payload;
  const auto colon = command.find(':');
  const std::string verb = command.substr(0, colon);
  const std::string argument = colon == std::string::npos ? "" : command.substr(colon + 1);
  const auto ms = [&] { return std::chrono::milliseconds(std::atoll(argument.c_str())); };

  if (verb == "echo") return {Status(), argument};
  if (verb == "sleep") {
    const auto until = std::chrono::steady_clock::now() + ms();
    while (std::chrono::steady_clock::now() < until) {
      if (std::chrono::steady_clock::now() >= job.deadline) {
        return {Status(StatusCode::kDeadlineExceeded, "worker stopped at the deadline"), ""};
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return {Status(), "slept"};
  }
  if (verb == "hang") {
    std::this_thread::sleep_for(ms());
    return {Status(), "hung"};
  }
  if (verb == "span") {
    const long long start = MonotonicNs();
    std::this_thread::sleep_for(ms());
    return {Status(), std::to_string(start) + " " + std::to_string(MonotonicNs()) + " " + std::to_string(getpid())};
  }
  if (verb == "crash") {
    const rlimit no_core{0, 0};  // no core file per test crash
    setrlimit(RLIMIT_CORE, &no_core);
    std::abort();
  }
  if (verb == "exit") _exit(std::atoi(argument.c_str()));
  if (verb == "throw") throw std::runtime_error("asked to throw");
  if (verb == "fail") return {Status(StatusCode::kInvalidArgument, argument, "/x"), "details"};
  if (verb == "pid") return {Status(), std::to_string(getpid())};
  if (verb == "fds") return {Status(), OpenFds()};
  if (verb == "alloc") {
    const auto bytes = static_cast<std::size_t>(std::atoll(argument.c_str())) << 20;
    auto block = std::make_unique<char[]>(bytes);  // throws std::bad_alloc past the limit
    std::memset(block.get(), 1, bytes);
    return {Status(), block[bytes - 1] == 1 ? "allocated" : "?"};
  }
  if (verb == "big") return {Status(), std::string(static_cast<std::size_t>(std::atoll(argument.c_str())), 'x')};
  return {Status(StatusCode::kInvalidArgument, "unknown test command '" + command + "'"), ""};
}

}  // namespace

int main() { return drc::pool::RunWorkerLoop(drc::pool::kWorkerFd, Handle); }
