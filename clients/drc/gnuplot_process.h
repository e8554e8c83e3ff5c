#pragma once

#include <string>

#include "common/status.h"

namespace drc::cli {

/// True when `name` can be run: a path (with a '/') that is executable, or
/// a name found executable on PATH (an empty PATH entry is the current
/// directory), as posix_spawnp would find it.
bool FindProgram(const std::string& name);

/// Runs `program script` (looked up on PATH) with its stdout and stderr
/// into the file `log` (truncated) and waits for it. Fails kInternal when
/// it cannot start, exits non-zero, dies of a signal, or exits 0 but wrote
/// a line with "error" to the log (gnuplot exits 0 after some plotting
/// errors and reports them only there); the message names the log.
Status RunGnuplot(const std::string& program, const std::string& script, const std::string& log);

}  // namespace drc::cli
