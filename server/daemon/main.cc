// drcd: main only wires (userver-samples style); see daemon.h.
#include <pthread.h>

#include <csignal>
#include <iostream>
#include <mutex>

#include "server/daemon/daemon.h"
#include "server/daemon/daemon_options.h"
#include "server/daemon/solver_worker.h"

int main(int argc, char** argv) {
  using namespace drc::daemon;
  drc::StatusOr<DaemonOptions> options =
      ParseDaemonOptions(std::vector<std::string>(argv + 1, argv + argc), ProcessEnvironment());
  if (!options.ok()) {
    std::cerr << "drcd: " << options.status().message() << "\n" << DaemonUsage();
    return 2;
  }
  // A worker is exec'd by the pool; it must start before any thread.
  if (options->worker_mode) return RunSolverWorker();
  if (options->show_help) {
    std::cout << DaemonUsage();
    return 0;
  }
  if (options->show_version) {
    std::cout << "drcd 0.1.0\n";
    return 0;
  }
  // Block the shutdown signals in every thread; RunDaemon waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  // Without the mask a SIGTERM would kill drcd mid-step instead of reaching
  // RunDaemon's sigwait; without SIG_IGN a client that hangs up would kill
  // it with SIGPIPE. Neither call fails for these arguments, but if one did
  // drcd must not serve.
  if (const int error = pthread_sigmask(SIG_BLOCK, &signals, nullptr); error != 0) {
    std::cerr << "drcd: cannot block SIGTERM and SIGINT (error " << error << ")\n";
    return 1;
  }
  if (std::signal(SIGPIPE, SIG_IGN) == SIG_ERR) {
    std::cerr << "drcd: cannot ignore SIGPIPE\n";
    return 1;
  }
  std::mutex log_mutex;
  return RunDaemon(*options, [&log_mutex](const std::string& line) {
    std::lock_guard<std::mutex> lock(log_mutex);
    std::cerr << line << std::endl;
  });
}
