#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace drc::cli {

/// `drc experiment table1 [--json] [--seed S] [--lambda L]... [--method M]...
/// [--runs R] [--steps T] [--gradient-epsilon E]... [--kernel-epsilon E]...
/// [--noise V] [--mismatch diagonal|every-entry]`:
/// the paper's Table 1 (scenario tube MPC, gradient regularization and
/// Kernel DRC at each lambda, one row per radius given) in closed loop, with
/// the paper's numbers beside ours.
///
/// `drc experiment small-samples [--json] [--count N]... [--alpha A]
/// [--lambda L]... [--method scenario|kernel]... [--seed S] [--runs R]
/// [--steps T] [--noise V]`: the scenario method and Kernel DRC with the
/// Lemma 1 radius for N scenarios (default N in {5, 10, 20, 34}, alpha 0.15,
/// lambda 0, noise 0.2 I as in the paper's Figure 2(c)).
///
/// `drc experiment figures ...`: see RunFiguresCommand.
///
/// Progress goes to `error`, the table to `output`. Returns the process exit
/// code (kExitBadInput for bad flags, kExitFailure for a failed closed loop).
/// `arguments` starts after "experiment".
int RunExperimentCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error);

}  // namespace drc::cli
