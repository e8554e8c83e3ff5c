#include "server/store/data_dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace drc::store {
namespace {

int OpenRetrying(const std::string& path, int flags) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), flags, 0600);
  } while (fd < 0 && errno == EINTR);
  return fd;
}

// flock(LOCK_EX | LOCK_NB) on `fd`, which was opened from `path`.
Status LockExclusive(int fd, const std::string& path, const std::string& data_dir) {
  int rc = -1;
  do {
    rc = ::flock(fd, LOCK_EX | LOCK_NB);
  } while (rc != 0 && errno == EINTR);
  if (rc == 0) return Status();
  if (errno == EWOULDBLOCK) {
    return Status(StatusCode::kUnavailable,
                  "data dir " + data_dir + " is in use by another store (" + path + " is locked)");
  }
  return Status(StatusCode::kInternal, "cannot lock " + path + ": " + std::strerror(errno));
}

}  // namespace

DataDirLock::DataDirLock(DataDirLock&& other) noexcept
    : directory_fd_(std::exchange(other.directory_fd_, -1)), file_fd_(std::exchange(other.file_fd_, -1)) {}

DataDirLock& DataDirLock::operator=(DataDirLock&& other) noexcept {
  if (this != &other) {
    Release();
    directory_fd_ = std::exchange(other.directory_fd_, -1);
    file_fd_ = std::exchange(other.file_fd_, -1);
  }
  return *this;
}

DataDirLock::~DataDirLock() { Release(); }

// Closing the last descriptor of an open file releases its flock; close's
// failure cannot keep the lock, so there is nothing to report.
void DataDirLock::Release() {
  if (file_fd_ >= 0) ::close(std::exchange(file_fd_, -1));
  if (directory_fd_ >= 0) ::close(std::exchange(directory_fd_, -1));
}

StatusOr<DataDirLock> DataDirLock::Acquire(const std::string& data_dir) {
  DataDirLock lock;
  lock.directory_fd_ = OpenRetrying(data_dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (lock.directory_fd_ < 0) {
    return Status(StatusCode::kInternal, "cannot open data dir " + data_dir + ": " + std::strerror(errno));
  }
  DRC_RETURN_IF_ERROR(LockExclusive(lock.directory_fd_, data_dir, data_dir));
  const std::string path = data_dir + "/drcd.lock";
  lock.file_fd_ = OpenRetrying(path, O_RDWR | O_CREAT | O_CLOEXEC);
  if (lock.file_fd_ < 0) {
    return Status(StatusCode::kInternal, "cannot create lock file " + path + ": " + std::strerror(errno));
  }
  DRC_RETURN_IF_ERROR(LockExclusive(lock.file_fd_, path, data_dir));
  return lock;
}

}  // namespace drc::store
