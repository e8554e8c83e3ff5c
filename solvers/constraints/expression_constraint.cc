#include "solvers/constraints/expression_constraint.h"

#include <utility>

namespace drc {

ExpressionConstraint::ExpressionConstraint(std::string text, CompiledExpression compiled, int num_decision,
                                           int num_uncertain)
    : UncertainConstraintImpl(num_decision, num_uncertain),
      text_(std::move(text)),
      compiled_(std::move(compiled)) {}

StatusOr<std::unique_ptr<ExpressionConstraint>> ExpressionConstraint::Create(std::string text, int num_decision,
                                                                             int num_uncertain,
                                                                             const ExpressionLimits& limits) {
  if (num_decision < 1) {
    return Status::Invalid("", "needs at least one decision variable (n = " + std::to_string(num_decision) + ")");
  }
  if (num_uncertain < 0) {
    return Status::Invalid("", "number of uncertainties must be non-negative (m = " +
                                   std::to_string(num_uncertain) + ")");
  }
  StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(text, num_decision, num_uncertain, limits);
  if (!compiled.ok()) return compiled.status();
  return std::unique_ptr<ExpressionConstraint>(
      new ExpressionConstraint(std::move(text), std::move(compiled).value(), num_decision, num_uncertain));
}

ConstraintHessianInX ExpressionConstraint::HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  return compiled_.HessianInX(x, xi);
}

ConstraintGradientInX ExpressionConstraint::GradientInX(const Eigen::VectorXd& x,
                                                        const Eigen::VectorXd& xi) const {
  return compiled_.GradientInX(x, xi);
}

GradientNormInX ExpressionConstraint::GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                                      bool with_hessian) const {
  return compiled_.GradientNormInX(x, xi, with_hessian);
}

}  // namespace drc
