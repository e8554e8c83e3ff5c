#pragma once

#include "solvers/common/autodiff.h"
#include "solvers/constraints/derivative_results.h"
#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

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

/// ||grad_xi C|| with its x-gradient, and with `with_hessian` its x-Hessian:
/// the constraint's own UncertainConstraint::GradientNormInX (nested
/// AutoDiff unless overridden). Where the norm is below 1e-12 it is not
/// differentiable; grad_x and hess_x are then zero.
inline GradientNormInX EvalGradientNorm(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& xi, bool with_hessian) {
  return constraint.GradientNormInX(x, xi, with_hessian);
}

/// The nested-AutoDiff gradient norm (two AutoDiff levels for the gradient,
/// three for the Hessian: third derivatives of C), whatever the constraint
/// overrides (the reference that faster overrides are tested against).
GradientNormInX AutoDiffGradientNormInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& xi, bool with_hessian);

}  // namespace drc
