#pragma once

// A primal-dual interior-point method for convex quadratic programs over the
// nonnegative orthant and second-order cones (Mehrotra's predictor-corrector
// with Nesterov-Todd scaling), with an OSQP-like lifecycle: Setup analyses
// the structure once (the KKT matrix's pattern and its fill-reducing
// ordering), Update* change values of the same structure, Solve runs the
// method. Written here because no Debian package provides such a solver
// (OSQP, HPIPM, qpOASES, Clarabel and ECOS are all absent).

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "common/status.h"

namespace drc {

/// The problem, in the standard conic form
///   minimize    0.5 x'Px + q'x
///   subject to  A x = b,
///               G x + s = h,  s in K = R+^num_linear x SOC(cone_sizes[0]) x ...
/// where SOC(d) = {(t, u) in R x R^(d-1) : ||u|| <= t}. x has n entries, A is
/// p x n, G is (num_linear + sum(cone_sizes)) x n; the first num_linear rows
/// of G are linear inequalities, each later group of cone_sizes[c] rows one
/// cone (its first row the bound t). P is symmetric positive semidefinite;
/// the solver reads only its upper triangle (row <= column), so either that
/// triangle or both may be stored.
struct ConicQp {
  Eigen::SparseMatrix<double> P;
  Eigen::VectorXd q;
  Eigen::SparseMatrix<double> A;
  Eigen::VectorXd b;
  Eigen::SparseMatrix<double> G;
  Eigen::VectorXd h;
  int num_linear = 0;
  std::vector<int> cone_sizes;  ///< each >= 1

  int num_variables() const { return static_cast<int>(q.size()); }
  /// Consistent sizes and finite numbers; failures name the member ("/G").
  Status Validate() const;
};

/// Settings of a ConicQpSolver; the defaults suit small, well-scaled
/// problems such as the SQP subproblems of drc.
struct ConicQpSettings {
  /// Relative tolerance on the primal and dual residuals and on the duality
  /// gap s'z (relative to the objective's magnitude, plus 1).
  double tolerance = 1e-10;
  /// Relative size of a Farkas certificate's residual below which the
  /// problem is declared primal or dual infeasible.
  double infeasibility_tolerance = 1e-8;
  int max_iterations = 100;
  /// The solve ends with kTimeLimit at this instant (checked every iteration).
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  /// Static regularization of the KKT system: +delta on P, -delta on the
  /// equality and cone blocks, undone by iterative refinement.
  double regularization = 1e-9;
  int refinement_steps = 3;
  /// Fraction of the distance to the cone's boundary a step may go.
  double step_fraction = 0.99;

  Status Validate() const;
};

/// The solver's verdict.
enum class ConicQpStatus {
  kOptimal,
  kPrimalInfeasible,  ///< certificate: (y, z) with z in K, A'y + G'z = 0, b'y + h'z < 0
  kDualInfeasible,    ///< certificate: x with Px = 0, Ax = 0, -Gx in K, q'x < 0 (unbounded)
  kIterationLimit,
  kTimeLimit,
  kNumericalError,    ///< the KKT system could not be factored or no progress was made
  /// No further progress, at a point within kReducedAccuracyFactor times
  /// the tolerances (rounding in an ill-conditioned system): usable, with
  /// the residuals it reached.
  kReducedAccuracy,
};

/// How much looser than the tolerances a stalled point may be and still be
/// reported kReducedAccuracy rather than kNumericalError.
inline constexpr double kReducedAccuracyFactor = 1e4;

/// "optimal", "primal_infeasible", "dual_infeasible", "iteration_limit",
/// "time_limit", "numerical_error", "reduced_accuracy".
const char* ConicQpStatusName(ConicQpStatus status);

/// What a solve found. On kOptimal, (x, y, z, s) satisfy the KKT conditions
///   P x + q + A'y + G'z = 0,  A x = b,  G x + s = h,  s, z in K,  s'z = 0
/// to the tolerance. On kPrimalInfeasible (y, z) holds the certificate, on
/// kDualInfeasible x holds it, each scaled to unit infinity norm.
struct ConicQpSolution {
  ConicQpStatus status = ConicQpStatus::kNumericalError;
  Eigen::VectorXd x, y, z, s;
  double objective = 0;
  int iterations = 0;
  double primal_residual = 0;  ///< max(||Ax - b||inf, ||Gx + s - h||inf)
  double dual_residual = 0;    ///< ||Px + q + A'y + G'z||inf
  double gap = 0;              ///< s'z
};

class ConicQpKkt;
namespace qp_internal {
struct ConeShape;
}  // namespace qp_internal

/// Solves ConicQps of one structure again and again. Not thread-safe.
class ConicQpSolver {
 public:
  ConicQpSolver();
  ~ConicQpSolver();
  ConicQpSolver(const ConicQpSolver&) = delete;
  ConicQpSolver& operator=(const ConicQpSolver&) = delete;

  /// Takes `problem`'s data and analyses its structure. Fails with
  /// kInvalidArgument (the member named) on inconsistent sizes, non-finite
  /// numbers or bad settings.
  Status Setup(const ConicQp& problem, const ConicQpSettings& settings);
  /// New q, b, h (same lengths). Fails with kInvalidArgument otherwise.
  Status UpdateVectors(const Eigen::VectorXd& q, const Eigen::VectorXd& b, const Eigen::VectorXd& h);
  /// New values for P, A and G. Each must have the set-up matrix's pattern or
  /// a subset of it (an entry absent now is a zero); fails otherwise.
  Status UpdateMatrices(const Eigen::SparseMatrix<double>& P, const Eigen::SparseMatrix<double>& A,
                        const Eigen::SparseMatrix<double>& G);
  /// The settings of the next solves (validated); a new regularization
  /// takes effect at the next Setup.
  Status UpdateSettings(const ConicQpSettings& settings);

  /// A starting point for the next Solve only (x of length n, y of p, z and
  /// s of m), such as the previous solution of a nearby problem. Solve moves
  /// s and z into the interior of K by at least `margin` (> 0; the smaller,
  /// the closer the start stays to the given point and the fewer iterations
  /// a good guess needs, the larger, the better centred a poor guess is).
  /// A problem without inequality rows is solved directly and ignores it.
  /// Fails with kInvalidArgument (the member named) on a wrong length, a
  /// non-finite number or a bad margin; nothing is kept then.
  Status WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& z,
                   const Eigen::VectorXd& s, double margin);

  /// Runs the method from the warm start given since the last Solve, or
  /// from its own starting point (the least-squares point, as CVXOPT's).
  /// Fails only when not set up; every verdict on the problem is
  /// solution->status.
  Status Solve(ConicQpSolution* solution);

  const ConicQp& problem() const { return problem_; }

 private:
  ConicQp problem_;
  ConicQpSettings settings_;
  std::unique_ptr<qp_internal::ConeShape> shape_;
  std::unique_ptr<ConicQpKkt> kkt_;
  struct IterationWork;
  std::unique_ptr<IterationWork> work_;
  // The next Solve's start (x, y, z, s), empty for the cold start.
  ConicQpSolution warm_start_;
  double warm_margin_ = 0;
  bool has_warm_start_ = false;
};

}  // namespace drc
