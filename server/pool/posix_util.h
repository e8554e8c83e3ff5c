#pragma once

// Small POSIX helpers shared by the pool's frame, worker and supervisor code.
// Internal to server/pool; nothing here is part of the pool's interface.

#include <poll.h>

#include <chrono>
#include <string>

#include "common/status.h"

namespace drc::pool {

/// The steady clock the pool measures deadlines with. On Linux (libstdc++)
/// it reads CLOCK_MONOTONIC, which is system-wide, so a time point taken in
/// drcd means the same instant in a worker process.
using Clock = std::chrono::steady_clock;

/// "No deadline": the latest representable time point.
inline constexpr Clock::time_point kNoDeadline = Clock::time_point::max();

/// `t + d`, clamped to kNoDeadline instead of overflowing (so "no deadline
/// plus a grace period" stays "no deadline"). `d` must not be negative.
Clock::time_point SaturatingAdd(Clock::time_point t, Clock::duration d);

/// Milliseconds from `from` to `to` as a double (negative if `to` is earlier).
double MillisecondsBetween(Clock::time_point from, Clock::time_point to);

/// The description of errno value `err` ("No such file or directory"),
/// thread-safe (strerror is not).
std::string ErrnoText(int err);

/// Waits until `fd` reports one of `events` (or POLLHUP/POLLERR, which the
/// following read or write will turn into its own error) or `deadline`
/// passes. EINTR restarts the wait with the remaining time. kDeadlineExceeded
/// naming `what` on timeout; kInternal when poll itself fails.
Status WaitForFd(int fd, short events, Clock::time_point deadline, const char* what);

/// ppoll on `fds` until one is ready or `deadline` (kNoDeadline: forever).
/// Returns the number of ready descriptors, 0 on timeout, and retries EINTR
/// internally only when the deadline has not yet passed; -1 with errno set
/// on any other failure.
int PollUntil(struct pollfd* fds, nfds_t count, Clock::time_point deadline);

}  // namespace drc::pool
