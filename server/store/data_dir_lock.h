#pragma once

#include <string>

#include "solvers/common/status.h"

namespace drc::store {

/// An exclusive advisory lock (flock(2)) on `<data_dir>/drcd.lock`, held for
/// the lifetime of the object. Two daemons on one data dir would each take
/// the other's controllers for their own and interleave steps; with the lock
/// the second one fails at start instead. The kernel drops the lock when the
/// process dies, so kill -9 never leaves a stale lock behind.
///
/// The descriptor is close-on-exec; a process forked (not exec'd) from the
/// holder shares the lock until it exits, so fork workers before opening the
/// store, or exec them. Move-only.
class DataDirLock {
 public:
  /// Holds no lock (what a moved-from one becomes).
  DataDirLock() = default;
  /// The lock moves; `other` holds none afterwards.
  DataDirLock(DataDirLock&& other) noexcept;
  DataDirLock& operator=(DataDirLock&& other) noexcept;
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;
  /// Releases the lock by closing the descriptor.
  ~DataDirLock();

  /// Takes the lock without waiting. kUnavailable when another holder has
  /// it (another drcd, or another Store in this process); kInternal naming
  /// the path when the lock file cannot be created (e.g. not writable).
  static StatusOr<DataDirLock> Acquire(const std::string& data_dir);

 private:
  explicit DataDirLock(int fd) : fd_(fd) {}

  int fd_ = -1;
};

}  // namespace drc::store
