#pragma once

#include <string>

#include "common/status.h"

namespace drc::store {

/// An exclusive advisory lock (flock(2)) on the data dir, held for the
/// lifetime of the object. Two daemons on one data dir would each take the
/// other's controllers for their own and interleave steps; with the lock
/// the second one fails at start instead. The kernel drops the lock when the
/// process dies, so kill -9 never leaves a stale lock behind.
///
/// The lock is taken on an open descriptor of the data directory itself, so
/// no file operation defeats it: deleting or replacing `drcd.lock` (or any
/// other file in the dir) leaves the directory, and its lock, as it was. The
/// lock file is locked too, for older drcd builds that only look at it.
///
/// The descriptors are close-on-exec; a process forked (not exec'd) from the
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
  /// Releases the lock by closing the descriptors.
  ~DataDirLock();

  /// Takes the lock without waiting. kUnavailable when another holder has
  /// it (another drcd, or another Store in this process); kInternal naming
  /// the path when the directory cannot be opened or the lock file cannot
  /// be created (e.g. not writable).
  static StatusOr<DataDirLock> Acquire(const std::string& data_dir);

 private:
  void Release();

  int directory_fd_ = -1;
  int file_fd_ = -1;
};

}  // namespace drc::store
