#pragma once

#include <Eigen/Dense>

namespace drc {

/// C and its first derivatives at (x, xi).
struct ConstraintGradients {
  double value = 0;
  Eigen::VectorXd grad_x;   ///< dC/dx, length n.
  Eigen::VectorXd grad_xi;  ///< dC/dxi, length m.
};

/// C, its gradient and Hessian in x at (x, xi), xi held fixed.
struct ConstraintHessianInX {
  double value = 0;
  Eigen::VectorXd grad_x;  ///< length n.
  Eigen::MatrixXd hess_x;  ///< n x n, symmetric.
};

/// C and its gradient in x at (x, xi), xi held fixed.
struct ConstraintGradientInX {
  double value = 0;
  Eigen::VectorXd grad_x;  ///< length n.
};

/// r(x) = ||grad_xi C(x, xi)||_2 and its derivatives in x, xi held fixed:
/// the gradient regularizer of one scenario.
struct GradientNormInX {
  double norm = 0;               ///< r(x).
  Eigen::VectorXd grad_xi;       ///< grad_xi C, length m.
  Eigen::MatrixXd mixed;         ///< d/dx grad_xi C, m x n.
  Eigen::VectorXd grad_x;        ///< dr/dx, length n (zero where r == 0).
  Eigen::MatrixXd hess_x;        ///< d2r/dx2, n x n; empty unless asked for.
};

}  // namespace drc
