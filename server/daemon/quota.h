#pragma once

// A per-token quota of the daemon (controllers, queued experiment runs) and
// how its refusals are counted for /metrics.

#include <cstdint>
#include <functional>
#include <utility>

#include "common/status.h"

namespace drc::daemon {

/// One quota: at most `limit` of something per owner (bearer token).
struct Quota {
  /// The most an owner may hold; 0 means no limit.
  std::int64_t limit = 0;
  /// Called once for every request refused for this quota (e.g. to count
  /// it in drcd_quota_rejections_total); may be empty. Must not throw.
  std::function<void()> on_rejection;

  /// Reports a refusal and returns `status` (the refusal's answer).
  Status Rejected(Status status) const {
    if (on_rejection) on_rejection();
    return status;
  }
};

}  // namespace drc::daemon
