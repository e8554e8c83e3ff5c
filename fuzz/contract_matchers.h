#pragma once

// gmock matchers for the Status a contract check returns (contract_status.h),
// for the contract tests only.

#include <gmock/gmock.h>

#include "common/status.h"

namespace drc::fuzz {

/// Matches an ok Status: the contract held. On a mismatch the test prints
/// which promise broke (Status::ToString).
MATCHER(HoldsContract, "holds the contract") {
  if (!arg.ok()) *result_listener << arg.ToString();
  return arg.ok();
}

}  // namespace drc::fuzz
