#include "solvers/nlp/solve_status.h"

namespace drc {

const char* SolveStatusName(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOptimal: return "optimal";
    case SolveStatus::kInfeasible: return "infeasible";
    case SolveStatus::kIterationLimit: return "iteration_limit";
    case SolveStatus::kTimeLimit: return "time_limit";
    case SolveStatus::kNumericalError: return "numerical_error";
    case SolveStatus::kCancelled: return "cancelled";
  }
  return "unknown";
}

}  // namespace drc
