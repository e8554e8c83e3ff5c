#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace drc::cli {

/// `drc experiment table1 [--json] [--seed S] [--lambda L]... [--method M]...
/// [--runs R] [--steps T] [--gradient-epsilon E] [--kernel-epsilon E] [--noise V]
/// [--mismatch diagonal|every-entry]`:
/// the paper's Table 1 (scenario tube MPC, gradient regularization and
/// Kernel DRC at each lambda) in closed loop, with the paper's numbers
/// beside ours. Progress goes to `error`, the table to `output`. Returns the
/// process exit code. `arguments` starts after "experiment".
int RunExperimentCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error);

}  // namespace drc::cli
