#pragma once

#include <Eigen/Dense>

#include "common/status.h"

namespace drc {

/// Largest state or input dimension accepted; beyond it the dense offline
/// computations (DARE, scenario storage) stop being interactive.
inline constexpr int kMaxLtiDimension = 64;

/// A discrete-time linear plant x+ = A x + B u + w with n states and m
/// inputs. Plain value type; owns its matrices.
struct LtiSystem {
  /// State transition, n x n.
  Eigen::MatrixXd A;
  /// Input matrix, n x m.
  Eigen::MatrixXd B;
};

/// Checks that A is square n x n with 1 <= n <= 64, B is n x m with
/// 1 <= m <= 64, and both are finite. Fails with kInvalidArgument at
/// "/system/A" or "/system/B".
Status ValidateLtiSystem(const LtiSystem& system);

/// The stage cost x'Qx + u'Ru of the LQR and of the MPC. Plain value type.
struct QuadraticCost {
  /// State weight, n x n, symmetric positive semidefinite.
  Eigen::MatrixXd Q;
  /// Input weight, m x m, symmetric positive definite.
  Eigen::MatrixXd R;
};

/// Checks `cost` for a system with `n` states and `m` inputs: Q is n x n
/// symmetric positive semidefinite, R is m x m symmetric positive definite,
/// both finite. Symmetry is to a relative 1e-9 (of the largest entry);
/// definiteness is judged from the eigenvalues with a relative tolerance of
/// 1e-12 of the largest one. Fails with kInvalidArgument at "/cost/Q" or
/// "/cost/R".
Status ValidateCost(const QuadraticCost& cost, int n, int m);

}  // namespace drc
