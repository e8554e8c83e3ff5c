#include "server/pool/posix_util.h"

#include <string.h>  // strerrordesc_np (GNU)
#include <time.h>

#include <cerrno>

namespace drc::pool {

Clock::time_point SaturatingAdd(Clock::time_point t, Clock::duration d) {
  if (t >= Clock::time_point::max() - d) return Clock::time_point::max();
  return t + d;
}

double MillisecondsBetween(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

std::string ErrnoText(int err) {
  // strerrordesc_np returns a pointer to a constant table entry (no locale,
  // no shared buffer), unlike strerror.
  const char* text = ::strerrordesc_np(err);
  if (text == nullptr) return "errno " + std::to_string(err);
  return text;
}

int PollUntil(struct pollfd* fds, nfds_t count, Clock::time_point deadline) {
  while (true) {
    timespec timeout{};
    timespec* timeout_ptr = nullptr;
    if (deadline != kNoDeadline) {
      const auto remaining = deadline - Clock::now();
      if (remaining > Clock::duration::zero()) {
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(remaining).count();
        timeout.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
        timeout.tv_nsec = static_cast<long>(ns % 1'000'000'000);
      }
      timeout_ptr = &timeout;
    }
    const int ready = ::ppoll(fds, count, timeout_ptr, nullptr);
    if (ready >= 0) return ready;
    if (errno != EINTR) return -1;
  }
}

Status WaitForFd(int fd, short events, Clock::time_point deadline, const char* what) {
  pollfd entry{fd, events, 0};
  const int ready = PollUntil(&entry, 1, deadline);
  if (ready < 0) {
    return Status(StatusCode::kInternal, std::string("poll failed while ") + what + ": " + ErrnoText(errno));
  }
  if (ready == 0) return Status(StatusCode::kDeadlineExceeded, std::string("timed out ") + what);
  return Status();
}

}  // namespace drc::pool
