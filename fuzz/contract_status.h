#pragma once

// What a contract check returns: an ok Status when the code under test kept
// its contract on the input, else ContractBroken's Status saying which
// promise it broke. Checks return instead of aborting so that tests can call
// them; the libFuzzer targets abort on a broken contract (AbortIfBroken),
// which makes libFuzzer save the input as a crash.

#include <string>
#include <string_view>

#include "common/status.h"

namespace drc::fuzz {

/// The message prefix of every broken contract; scripts/fuzz.sh looks for
/// it in a fuzzer's log.
inline constexpr std::string_view kContractBroken = "contract broken: ";

/// A broken contract: kInternal (a bug in the code under test, never the
/// input's fault), message "contract broken: `why`", and `field` (a JSON
/// pointer or an IDL member) when the broken promise is about one field.
Status ContractBroken(std::string why, std::string field = "");

/// Prints `status` (ToString) on stderr and aborts when it is not ok;
/// returns otherwise.
void AbortIfBroken(const Status& status);

}  // namespace drc::fuzz
