#pragma once

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/mpc/lti_system.h"

namespace drc {

/// The stabilizing solution of the discrete algebraic Riccati equation
///   P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q
/// with the LQR gain in the convention u = K x. Plain value type.
struct DareSolution {
  /// n x n, symmetric positive semidefinite; the LQR cost-to-go and the MPC
  /// terminal weight.
  Eigen::MatrixXd P;
  /// m x n, K = -(R + B'PB)^-1 B'PA (note the sign: u = K x).
  Eigen::MatrixXd K;
  /// n x n, Phi = A + B K; its spectral radius is < 1.
  Eigen::MatrixXd closed_loop;
  /// Doubling steps taken; each squares the closed loop, so P is accurate
  /// after about log2 of the Riccati iterations plain value iteration needs.
  int iterations = 0;
  /// Frobenius norm of the DARE residual divided by that of P (0 when P = 0).
  double residual = 0;
  /// Largest eigenvalue modulus of closed_loop.
  double spectral_radius = 0;
};

/// Solves the DARE of `system` and `cost` by the structured doubling
/// algorithm and checks the result: relative residual < 1e-8, P symmetric
/// positive semidefinite and a stable closed loop. Fails with
/// kInvalidArgument at the fields of ValidateLtiSystem / ValidateCost for bad
/// input, and at "/system" when no stabilizing solution is found ((A, B) not
/// stabilizable, (A, Q) not detectable, or numerically too ill-conditioned);
/// never returns non-finite numbers.
StatusOr<DareSolution> SolveDare(const LtiSystem& system, const QuadraticCost& cost);

}  // namespace drc
