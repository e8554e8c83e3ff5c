#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace drc::cli {

/// Exit codes of the drc command.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,    ///< the computation failed (solver or internal error)
  kExitBadInput = 2,   ///< the request or the command line is wrong
};

/// Runs `drc <operation> [FILE]` with `arguments` (without the program
/// name): reads the request JSON from FILE or `input`, writes the response
/// JSON to `output`, and a one-line error naming the field to `error`.
int RunDrcCommand(const std::vector<std::string>& arguments, std::istream& input, std::ostream& output,
                  std::ostream& error);

}  // namespace drc::cli
