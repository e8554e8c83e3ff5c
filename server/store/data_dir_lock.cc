#include "server/store/data_dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace drc::store {

DataDirLock::DataDirLock(DataDirLock&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

DataDirLock& DataDirLock::operator=(DataDirLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

// Closing the last descriptor of the open file releases the flock; close's
// failure cannot keep the lock, so there is nothing to report.
DataDirLock::~DataDirLock() {
  if (fd_ >= 0) ::close(fd_);
}

StatusOr<DataDirLock> DataDirLock::Acquire(const std::string& data_dir) {
  const std::string path = data_dir + "/drcd.lock";
  int fd = -1;
  do {
    fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    return Status(StatusCode::kInternal, "cannot create lock file " + path + ": " + std::strerror(errno));
  }
  DataDirLock lock(fd);
  int rc = -1;
  do {
    rc = ::flock(fd, LOCK_EX | LOCK_NB);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    if (errno == EWOULDBLOCK) {
      return Status(StatusCode::kUnavailable, "data dir " + data_dir + " is in use by another store (lock " + path +
                                                  " is held)");
    }
    return Status(StatusCode::kInternal, "cannot lock " + path + ": " + std::strerror(errno));
  }
  return lock;
}

}  // namespace drc::store
