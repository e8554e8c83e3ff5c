#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/nlp/nonlinear_program.h"
#include "solvers/nlp/solve_status.h"

namespace drc {

/// Settings of one Ipopt solve. Defaults suit the small, well-scaled
/// programs drc builds; Validate explains any value out of range.
struct IpoptOptions {
  double tolerance = 1e-8;         ///< Ipopt `tol` (scaled NLP error).
  int max_iterations = 3000;       ///< Ipopt `max_iter`.
  double time_limit_s = 10;        ///< Wall-clock limit, checked every iteration.
  int print_level = 0;             ///< 0..12; above 0 the log goes to NlpSolution::log, never stdout.
  /// `mu_strategy adaptive`: fewer iterations from a warm start; the
  /// monotone default is faster for cold solves (P-exp 18.5 vs 23 ms here).
  bool adaptive_barrier = false;
  /// 0: a robust solution must meet its tightened constraints exactly, not
  /// Ipopt's default bounds relaxed by 1e-8.
  double bound_relax_factor = 0;

  /// OK when every field is in range; otherwise invalid argument with an
  /// empty field and a message naming the field ("time_limit_s must be
  /// positive"); the caller prefixes the field's JSON pointer.
  Status Validate() const;
};

/// Primal-dual point to start from (a previous solution of the same
/// structure). Vectors must match the program's sizes.
struct NlpWarmStart {
  Eigen::VectorXd w;
  Eigen::VectorXd bound_lower_multipliers;
  Eigen::VectorXd bound_upper_multipliers;
  Eigen::VectorXd constraint_multipliers;
};

/// What a solve produced. Multipliers follow Ipopt's sign convention
/// (Lagrangian f + lambda' g; lambda_i >= 0 at an active upper bound).
struct NlpSolution {
  SolveStatus status = SolveStatus::kNumericalError;
  Eigen::VectorXd w;
  double objective = 0;
  Eigen::VectorXd constraint_values;
  Eigen::VectorXd constraint_multipliers;
  Eigen::VectorXd bound_lower_multipliers;
  Eigen::VectorXd bound_upper_multipliers;
  int iterations = 0;
  double solve_time_ms = 0;
  double constraint_violation = 0;  ///< max violation of g and w bounds at w
  std::string backend_status;       ///< the backend's own return code name
  std::string solver = "ipopt";     ///< which backend produced it: "ipopt" or "sqp"
  /// The KKT residual reached (Ipopt's scaled NLP error, or the SQP's same
  /// measure), comparable with the tolerance.
  double kkt_residual = 0;
  std::string log;                  ///< Ipopt's output when print_level > 0

  /// The point and multipliers, to warm-start the next solve.
  NlpWarmStart AsWarmStart() const;
};

/// What every backend checks before a solve: the program has variables
/// (kInvalidArgument otherwise) and a warm start, if given, has its sizes
/// (kInternal otherwise: a caller's programming error).
Status CheckProgramAndWarmStart(const NonlinearProgram& program, const NlpWarmStart* warm_start);

class IpoptApplicationHolder;

/// Solves NonlinearPrograms with Ipopt (exact Hessians, MUMPS). Holds one
/// Ipopt application, reused across solves. Not thread-safe, and since MUMPS
/// is not reentrant, at most one IpoptSolver may solve at a time in a process
/// (drc runs solves in single-threaded worker processes).
class IpoptSolver {
 public:
  IpoptSolver();
  ~IpoptSolver();
  IpoptSolver(const IpoptSolver&) = delete;
  IpoptSolver& operator=(const IpoptSolver&) = delete;

  /// Solves `program` from its initial guess, or from `warm_start` if not
  /// null. The wall clock is checked every iteration: past
  /// options.time_limit_s from the call the solve ends with kTimeLimit.
  /// Returns a failed Status only when the problem could not be attempted
  /// (bad options at "/options", inconsistent sizes, Ipopt internal
  /// failure); the verdict on the problem is solution->status.
  Status Solve(const NonlinearProgram& program, const IpoptOptions& options,
               const NlpWarmStart* warm_start, NlpSolution* solution);

 private:
  std::unique_ptr<IpoptApplicationHolder> application_;
};

}  // namespace drc
