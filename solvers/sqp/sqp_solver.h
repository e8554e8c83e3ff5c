#pragma once

// Sequential quadratic programming over a NonlinearProgram: exact Hessians
// of the Lagrangian (convexified where they are not positive semidefinite),
// each subproblem solved by the interior-point ConicQpSolver, an l1 merit
// function with a backtracking line search, and termination on the same
// KKT tolerance as Ipopt's. Rows the program declares second-order cones
// (NonlinearProgram::SecondOrderConeRows) go into the subproblem as exact
// cones, not as their smoothed linearization.

#include <memory>
#include <string>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/nlp/nonlinear_program.h"
#include "solvers/nlp/ipopt_solver.h"
#include "solvers/nlp/solve_status.h"

namespace drc {

/// Settings of one SQP solve.
struct SqpOptions {
  /// KKT tolerance, in Ipopt's scaling: stationarity (scaled by the
  /// multipliers' size as Ipopt's s_d), constraint violation and
  /// complementarity must all be below it.
  double tolerance = 1e-8;
  int max_iterations = 200;   ///< SQP iterations (each one QP solve)
  double time_limit_s = 10;   ///< wall clock from the call, checked in every QP iteration
  /// Real-time iteration: when > 0, exactly this many SQP iterations (fewer
  /// when converged first); the answer is the last iterate with the KKT
  /// residual it reached, and its status kOptimal only if that residual
  /// meets the tolerance (kIterationLimit otherwise).
  int real_time_iterations = 0;
  /// Starts each QP from the multipliers the SQP holds (those of the warm
  /// start, then of the last QP) with the step d = 0, instead of the QP's
  /// own cold start, when the current point violates no constraint by more
  /// than 1, moved into the cones' interior by 1e-4 or 0.3 times the
  /// violation, whichever is larger; a QP that does not end optimal from
  /// there is solved again cold. A QP from the shifted plan of an MPC step
  /// needs 5 rather than 8-10 interior-point iterations, the second QP of a
  /// cold Kernel DRC step 7 rather than 12. The first QP of a solve without
  /// warm-start multipliers always starts cold.
  bool warm_start_qp = true;
  /// In a solve that starts without multipliers (a cold one), while the
  /// KKT residual r exceeds 1e-3 each QP is solved to 1e-1 r (at most 1e-1)
  /// rather than to the QP's tolerance: far from the solution an exact
  /// subproblem costs interior-point iterations its step does not repay
  /// (Kernel DRC's cold MPC step: 48 with exact QPs, 33 at 1e-2 r, 28 at
  /// 1e-1 r; the SQP iterations stay 4). Below that residual the QPs
  /// are exact (the last ones decide how close the answer is to its
  /// cones' boundary), and so they are once the model is seen not to
  /// change between iterations (linear constraints, a quadratic objective:
  /// the QP is the problem). A warm-started solve (an MPC step, which one
  /// exact QP usually ends) and the real-time mode (a fixed number of
  /// iterations, each of which has to count) solve every QP exactly.
  bool inexact_cold_qps = true;
  /// > 0 writes one line per iteration into NlpSolution::log.
  int print_level = 0;

  /// OK when every field is in range; otherwise kInvalidArgument naming the
  /// field ("time_limit_s must be positive").
  Status Validate() const;
};

class SqpWorkspace;

/// Solves NonlinearPrograms by SQP. Keeps the subproblem's analysed
/// structure between solves of one program (an MPC controller's), and sets
/// up again when given a program of another structure. Not thread-safe;
/// unlike Ipopt (MUMPS) several may solve at once in one process.
class SqpSolver {
 public:
  SqpSolver();
  ~SqpSolver();
  SqpSolver(const SqpSolver&) = delete;
  SqpSolver& operator=(const SqpSolver&) = delete;

  /// Solves `program` from its initial guess, or from `warm_start` (its
  /// point and constraint multipliers) if not null. Returns a failed Status
  /// only when the problem could not be attempted (bad options, sizes that
  /// do not match); the verdict is solution->status, with solution->solver
  /// "sqp", the iterations and the KKT residual reached.
  Status Solve(const NonlinearProgram& program, const SqpOptions& options, const NlpWarmStart* warm_start,
               NlpSolution* solution);

 private:
  std::unique_ptr<SqpWorkspace> workspace_;
};

}  // namespace drc
