#pragma once

#include <string>

namespace drc {

/// The solver's verdict on a problem it was able to attempt. A call that
/// could not attempt the problem at all returns a failed Status instead.
enum class SolveStatus {
  kOptimal,         ///< Converged to the requested tolerance.
  kInfeasible,      ///< The constraints admit no point (as far as the solver can tell).
  kIterationLimit,  ///< Stopped at max_iterations.
  kTimeLimit,       ///< Stopped at the time limit or deadline.
  kNumericalError,  ///< Could not make progress (restoration failure, bad numbers).
  kCancelled,       ///< The caller asked it to stop.
};

/// "optimal", "infeasible", "iteration_limit", "time_limit", "numerical_error", "cancelled".
const char* SolveStatusName(SolveStatus status);

}  // namespace drc
