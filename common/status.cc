#include "common/status.h"

#include <cstdio>
#include <cstdlib>

namespace drc {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kInvalidArgument: return "invalid_argument";
    case StatusCode::kResourceExhausted: return "resource_exhausted";
    case StatusCode::kDeadlineExceeded: return "deadline_exceeded";
    case StatusCode::kNotFound: return "not_found";
    case StatusCode::kInternal: return "internal";
    case StatusCode::kUnavailable: return "unavailable";
    case StatusCode::kCancelled: return "cancelled";
    case StatusCode::kAborted: return "aborted";
    case StatusCode::kInsufficientStorage: return "insufficient_storage";
    case StatusCode::kQuotaExceeded: return "quota_exceeded";
    case StatusCode::kUnauthenticated: return "unauthenticated";
  }
  return "unknown";
}

std::string Status::ToString() const {
  if (ok()) return "ok";
  std::string text = StatusCodeName(code_);
  if (!field_.empty()) text += " at " + field_;
  return text + ": " + message_;
}

void AbortOnMissingValue(const Status& status) {
  std::fprintf(stderr, "fatal: the value of a failed StatusOr was used; its status: %s\n", status.ToString().c_str());
  std::abort();
}

}  // namespace drc
