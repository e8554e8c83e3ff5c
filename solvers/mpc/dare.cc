#include "solvers/mpc/dare.h"

#include "solvers/common/matrix_checks.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace drc {
namespace {

constexpr int kMaxDoublingIterations = 100;
constexpr double kConvergenceTolerance = 1e-14;
constexpr double kResidualTolerance = 1e-8;
// P comes out of sums of PSD terms, so only rounding can make it indefinite.
constexpr double kDefinitenessTolerance = 1e-10;

const char kNotStabilizable[] = "(A, B) is not stabilizable or (A, Q) not detectable: ";

Status NoStabilizingSolution(const std::string& detail) {
  return Status::Invalid("/system", kNotStabilizable + detail);
}

// The relative Frobenius test alone stops too early when the states are
// badly scaled: entries of P that are tiny next to ||P|| (a weakly weighted
// state) may still be far from converged. Comparing each change with
// sqrt(H_ii H_jj) is invariant under diagonal state scaling; once the
// doubled closed loop A_k underflows the change is exactly zero, so the test
// is always reachable for a stabilizing solution.
bool ConvergedPerEntry(const Eigen::MatrixXd& cost_to_go, const Eigen::MatrixXd& change) {
  const Eigen::VectorXd root_diagonal = cost_to_go.diagonal().cwiseMax(0.0).cwiseSqrt();
  for (Eigen::Index j = 0; j < change.cols(); ++j) {
    for (Eigen::Index i = 0; i < change.rows(); ++i) {
      if (std::abs(change(i, j)) > kConvergenceTolerance * root_diagonal(i) * root_diagonal(j)) return false;
    }
  }
  return true;
}

}  // namespace

StatusOr<DareSolution> SolveDare(const LtiSystem& system, const QuadraticCost& cost) {
  DRC_RETURN_IF_ERROR(ValidateLtiSystem(system));
  const Eigen::Index n = system.A.rows();
  const Eigen::Index m = system.B.cols();
  DRC_RETURN_IF_ERROR(ValidateCost(cost, static_cast<int>(n), static_cast<int>(m)));
  const Eigen::MatrixXd& A = system.A;
  const Eigen::MatrixXd& B = system.B;
  const Eigen::MatrixXd Q = 0.5 * (cost.Q + cost.Q.transpose());
  const Eigen::MatrixXd R = 0.5 * (cost.R + cost.R.transpose());

  // G_0 = B R^-1 B' as Y'Y with Y = L^-1 B', so it is PSD by construction.
  const Eigen::LLT<Eigen::MatrixXd> r_factor(R);
  if (r_factor.info() != Eigen::Success) return Status::Invalid("/cost/R", "R must be positive definite");
  const Eigen::MatrixXd input_root = r_factor.matrixL().solve(B.transpose());
  Eigen::MatrixXd transition = A;
  Eigen::MatrixXd control_gramian = input_root.transpose() * input_root;
  Eigen::MatrixXd cost_to_go = Q;
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n);

  int iterations = 0;
  while (iterations < kMaxDoublingIterations) {
    ++iterations;
    // W = I + G H has the eigenvalues 1 + eig(G H) >= 1 in exact arithmetic,
    // so a singular W only arises once the iterates have blown up. A merely
    // ill-conditioned W is not rejected here: strongly unstable plants pass
    // through such steps and still converge, and the final residual and
    // stability checks judge the answer.
    const Eigen::PartialPivLU<Eigen::MatrixXd> w_factor(identity + control_gramian * cost_to_go);
    const double reciprocal_condition = w_factor.rcond();
    if (!(reciprocal_condition > std::numeric_limits<double>::min())) {
      return NoStabilizingSolution("the doubling iteration broke down at step " + std::to_string(iterations) +
                                   " (I + G H is singular, reciprocal condition " +
                                   FormatNumber(reciprocal_condition) + ")");
    }
    const Eigen::MatrixXd solved_transition = w_factor.solve(transition);
    const Eigen::MatrixXd solved_gramian = w_factor.solve(control_gramian);
    Eigen::MatrixXd next_gramian = control_gramian + transition * solved_gramian * transition.transpose();
    Eigen::MatrixXd next_cost = cost_to_go + transition.transpose() * cost_to_go * solved_transition;
    Eigen::MatrixXd next_transition = transition * solved_transition;
    // Rounding makes the products slightly asymmetric, and the asymmetry
    // would otherwise grow with every doubling.
    next_gramian = 0.5 * (next_gramian + next_gramian.transpose()).eval();
    next_cost = 0.5 * (next_cost + next_cost.transpose()).eval();
    if (!next_gramian.allFinite() || !next_cost.allFinite() || !next_transition.allFinite()) {
      return NoStabilizingSolution("the doubling iteration diverged at step " + std::to_string(iterations));
    }
    const Eigen::MatrixXd change_matrix = next_cost - cost_to_go;
    const double change = change_matrix.norm();
    const double size = next_cost.norm();
    // Entries can still be finite when their norm overflows; an infinite
    // size would otherwise pass the relative convergence test.
    if (!std::isfinite(change) || !std::isfinite(size)) {
      return NoStabilizingSolution("the doubling iteration diverged at step " + std::to_string(iterations));
    }
    transition = std::move(next_transition);
    control_gramian = std::move(next_gramian);
    cost_to_go = std::move(next_cost);
    if (change <= kConvergenceTolerance * size && ConvergedPerEntry(cost_to_go, change_matrix)) break;
  }

  DareSolution solution;
  solution.P = std::move(cost_to_go);
  solution.iterations = iterations;
  const Eigen::MatrixXd& P = solution.P;
  const Eigen::MatrixXd input_cost = R + B.transpose() * P * B;
  const Eigen::LDLT<Eigen::MatrixXd> input_factor(input_cost);
  if (input_factor.info() != Eigen::Success || !input_factor.isPositive()) {
    return Status::Invalid("/system", "R + B'PB is not positive definite; the problem is too ill-conditioned");
  }
  const Eigen::MatrixXd cross = B.transpose() * P * A;
  solution.K = -input_factor.solve(cross);
  solution.closed_loop = A + B * solution.K;
  if (!solution.K.allFinite()) return NoStabilizingSolution("the gain K is not finite");

  const Eigen::EigenSolver<Eigen::MatrixXd> closed_loop_eigen(solution.closed_loop, false);
  if (closed_loop_eigen.info() != Eigen::Success) {
    return Status::Invalid("/system", "the eigenvalues of the closed loop A + B K did not converge");
  }
  solution.spectral_radius = closed_loop_eigen.eigenvalues().cwiseAbs().maxCoeff();
  if (!(solution.spectral_radius < 1.0)) {
    return NoStabilizingSolution("the closed loop has spectral radius " + FormatNumber(solution.spectral_radius));
  }

  // The DARE residual in the equivalent form Phi'P Phi + K'RK + Q - P: the
  // textbook form A'PA - A'PB S^-1 B'PA cancels terms of size ||A||^2 ||P||
  // and loses all accuracy for strongly unstable A.
  const Eigen::MatrixXd& closed_loop = solution.closed_loop;
  const Eigen::MatrixXd residual =
      closed_loop.transpose() * P * closed_loop + solution.K.transpose() * R * solution.K + Q - P;
  const double p_norm = P.norm();
  const double residual_norm = residual.norm();
  solution.residual = residual_norm == 0 ? 0.0 : residual_norm / p_norm;
  if (!(solution.residual < kResidualTolerance)) {
    return Status::Invalid("/system", "the Riccati solution is inaccurate (relative residual " +
                                          FormatNumber(solution.residual) +
                                          "); the problem is too ill-conditioned");
  }

  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> p_eigen(P, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd& p_eigenvalues = p_eigen.eigenvalues();
  if (p_eigen.info() != Eigen::Success ||
      p_eigenvalues(0) < -kDefinitenessTolerance * p_eigenvalues.cwiseAbs().maxCoeff()) {
    return Status::Invalid("/system", "the Riccati solution P is not positive semidefinite (eigenvalue " +
                                          FormatNumber(p_eigenvalues(0)) + ")");
  }
  return solution;
}

}  // namespace drc
