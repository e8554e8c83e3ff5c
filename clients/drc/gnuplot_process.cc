#include "clients/drc/gnuplot_process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

extern char** environ;

namespace drc::cli {

bool FindProgram(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::stringstream directories(path ? path : "");
  std::string directory;
  while (std::getline(directories, directory, ':')) {
    // An empty PATH entry means the current directory.
    const std::string candidate = directory.empty() ? name : directory + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate)) return true;
  }
  return false;
}

Status RunGnuplot(const std::string& program, const std::string& script, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>(script.c_str()), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return Status(StatusCode::kInternal, "cannot run " + program + ": " + std::strerror(spawned));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return Status(StatusCode::kInternal, std::string("waitpid: ") + std::strerror(errno));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    std::ifstream in(log);
    std::string line;
    while (std::getline(in, line)) {
      if (line.find("rror") != std::string::npos) {
        return Status(StatusCode::kInternal, "gnuplot reported: " + line + " (see " + log + ")");
      }
    }
    return Status();
  }
  if (WIFEXITED(status)) {
    return Status(StatusCode::kInternal,
                  program + " exited with status " + std::to_string(WEXITSTATUS(status)) + " (see " + log + ")");
  }
  return Status(StatusCode::kInternal, program + " was killed by signal " + std::to_string(WTERMSIG(status)));
}

}  // namespace drc::cli
