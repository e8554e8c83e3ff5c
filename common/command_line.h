#pragma once

// The one way drcd, drc and drc-dds read their command lines. The library
// is CLI11 (Debian's libcli11-dev, header-only): it gives --flag VALUE and
// --flag=VALUE, subcommands, and --help text for free, so no program keeps
// a hand-written argv loop. Its failures become a Status here whose field
// is the flag, as every other "the caller's input is wrong" in drc.
//
// The programs bind their flags to strings and convert them themselves: the
// same converter then checks a value from a flag and from an environment
// variable, its message says which was wrong, and CLI11 2.1's own number
// conversion (which wraps "-1" into an unsigned flag) is never used.

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/status.h"

namespace drc {

/// What a parsed command line asks for.
enum class CommandLineOutcome {
  kRun,       ///< run with the parsed flags
  kShowHelp,  ///< -h or --help was given: print app.help() to stdout, exit 0
};

/// An App for the program or subcommand `name` as its usage line spells it
/// ("drcd", "drc experiment figures"), with drc's conventions: the usage
/// line starts "usage: ", a flag given twice takes its last value (so a
/// script can append an override), and -h/--help prints the help.
std::unique_ptr<CLI::App> MakeCommandLine(const std::string& name, const std::string& description);

/// Parses `arguments` (without the program name) into the flags bound to
/// `app` and its subcommands. kShowHelp when -h/--help was given; app.help()
/// is then the help of the subcommand it was given to. Fails with
/// kInvalidArgument whose field is the flag ("--runs") and whose message
/// names it: a flag without its value ("--runs needs a value"), a word no
/// flag or positional takes ("unknown option --bogus (see --help)",
/// "unexpected argument x.json"), a missing subcommand (field "command").
StatusOr<CommandLineOutcome> ParseCommandLine(CLI::App& app, const std::vector<std::string>& arguments);

}  // namespace drc
