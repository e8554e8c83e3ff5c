#pragma once

#include "solvers/common/autodiff.h"
#include "solvers/constraints/derivative_results.h"
#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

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

/// Exact value, gradient and Hessian in x: the constraint's own
/// UncertainConstraint::HessianInX (nested AutoDiff unless overridden).
inline ConstraintHessianInX EvalHessianInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                           const Eigen::VectorXd& xi) {
  return constraint.HessianInX(x, xi);
}

/// Exact value and gradient in x only: UncertainConstraint::GradientInX.
inline ConstraintGradientInX EvalGradientInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                             const Eigen::VectorXd& xi) {
  return constraint.GradientInX(x, xi);
}

/// The nested-AutoDiff Hessian in x, whatever the constraint overrides
/// (the reference that faster overrides are tested against).
ConstraintHessianInX AutoDiffHessianInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& xi);
/// The AutoDiff gradient in x, whatever the constraint overrides.
ConstraintGradientInX AutoDiffGradientInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                          const Eigen::VectorXd& xi);

/// ||grad_xi C|| with its x-gradient, and with `with_hessian` its x-Hessian
/// (three nested AutoDiff levels: third derivatives of C). Where the norm is
/// below 1e-12 it is not differentiable; grad_x and hess_x are then zero.
GradientNormInX EvalGradientNorm(const UncertainConstraint& constraint,
                                 const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                 bool with_hessian);

}  // namespace drc
