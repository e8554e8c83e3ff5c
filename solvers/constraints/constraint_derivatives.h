#pragma once

#include "solvers/common/autodiff.h"
#include "solvers/constraints/uncertain_constraint.h"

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

/// r(x) = ||grad_xi C(x, xi)||_2 and its derivatives in x, xi held fixed:
/// the gradient regularizer of one scenario.
struct GradientNormInX {
  double norm = 0;               ///< r(x).
  Eigen::VectorXd grad_xi;       ///< grad_xi C, length m.
  Eigen::MatrixXd mixed;         ///< d/dx grad_xi C, m x n.
  Eigen::VectorXd grad_x;        ///< dr/dx, length n (zero where r == 0).
  Eigen::MatrixXd hess_x;        ///< d2r/dx2, n x n; empty unless asked for.
};

/// Exact value and gradients (one forward AutoDiff pass over n + m inputs).
ConstraintGradients EvalGradients(const UncertainConstraint& constraint,
                                  const Eigen::VectorXd& x, const Eigen::VectorXd& xi);

/// Exact value, gradient and Hessian in x (nested AutoDiff over n inputs).
ConstraintHessianInX EvalHessianInX(const UncertainConstraint& constraint,
                                    const Eigen::VectorXd& x, const Eigen::VectorXd& xi);

/// ||grad_xi C|| with its x-gradient, and with `with_hessian` its x-Hessian
/// (three nested AutoDiff levels: third derivatives of C). Where the norm is
/// below 1e-12 it is not differentiable; grad_x and hess_x are then zero.
GradientNormInX EvalGradientNorm(const UncertainConstraint& constraint,
                                 const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                 bool with_hessian);

}  // namespace drc
