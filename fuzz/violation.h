#pragma once

// What a contract check returns: nothing when the code under test kept its
// contract on the input, else a sentence saying which promise it broke.
// Checks return instead of aborting so that tests can call them; the
// libFuzzer targets abort on a violation (AbortOnViolation), which makes
// libFuzzer save the input as a crash.

#include <optional>
#include <string>

namespace drc::fuzz {

/// nullopt: the contract held; otherwise what broke.
using Violation = std::optional<std::string>;

/// Prints "contract violated: ..." on stderr and aborts when `violation` is
/// set; returns otherwise.
void AbortOnViolation(const Violation& violation);

}  // namespace drc::fuzz
