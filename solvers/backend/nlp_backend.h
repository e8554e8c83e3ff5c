#pragma once

// The choice between drc's two NLP backends: the SQP (solvers/sqp, fast,
// structure-exploiting) and Ipopt (solvers/nlp, the reference).

#include <string>

#include "common/status.h"
#include "solvers/nlp/ipopt_solver.h"
#include "solvers/nlp/nonlinear_program.h"
#include "solvers/sqp/sqp_solver.h"

namespace drc {

/// Which backend solves.
enum class SolverChoice {
  kAuto,   ///< the SQP; Ipopt again from the same start when the SQP does not end optimal
  kSqp,    ///< the SQP alone
  kIpopt,  ///< Ipopt alone
};

/// "auto", "sqp", "ipopt".
const char* SolverChoiceName(SolverChoice choice);
/// Parses a name above; kInvalidArgument (empty field) on anything else.
StatusOr<SolverChoice> ParseSolverChoice(const std::string& name);

/// What a caller sets for a solve, whichever backend runs it.
struct SolverOptions {
  SolverChoice solver = SolverChoice::kAuto;
  double tolerance = 1e-8;   ///< KKT tolerance of either backend
  int max_iterations = 3000; ///< Ipopt's iterations; the SQP's are capped at min(this, 200)
  double time_limit_s = 10;  ///< wall clock of the whole solve (both backends under kAuto)
  int print_level = 0;       ///< 0..12; above 0 the backend's log goes to NlpSolution::log
  /// SQP only (ignored by Ipopt): > 0 runs this many SQP iterations per
  /// solve (real-time iteration), see SqpOptions.
  int real_time_iterations = 0;

  /// OK when every field is in range; otherwise kInvalidArgument with the
  /// field named in the message ("time_limit_s must be positive"); the
  /// caller prefixes the JSON pointer.
  Status Validate() const;
  IpoptOptions ForIpopt() const;
  SqpOptions ForSqp() const;
};

/// A real-time iterate this feasible (NlpSolution::constraint_violation) is
/// an answer, not a failure.
inline constexpr double kRealTimeFeasibility = 1e-6;

/// Whether `solution` is the answer real-time mode asked for: the options
/// have real_time_iterations > 0 and the solve used them up
/// (kIterationLimit) at a point feasible to kRealTimeFeasibility. kAuto
/// keeps such an answer instead of running Ipopt; a controller applies it.
bool IsRealTimeAnswer(const SolverOptions& options, const NlpSolution& solution);

/// Holds one solver of each kind and runs the chosen one.
class NlpBackend {
 public:
  /// Solves with options.solver. Under kAuto a warm start goes to both
  /// backends; solution->solver says which produced the answer and
  /// solution->iterations counts that backend's iterations. Fails only when
  /// the problem could not be attempted.
  Status Solve(const NonlinearProgram& program, const SolverOptions& options, const NlpWarmStart* warm_start,
               NlpSolution* solution);

  /// The Ipopt backend, for the evaluations that need it directly.
  IpoptSolver* ipopt() { return &ipopt_; }

 private:
  IpoptSolver ipopt_;
  SqpSolver sqp_;
};

}  // namespace drc
