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

}  // namespace drc
