#pragma once

#include <memory>
#include <string>

#include "common/status.h"
#include "solvers/constraints/expression.h"
#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

/// C(x, xi) given as a formula text (see CompiledExpression for the
/// grammar), compiled once at creation. With num_uncertain = 0 it is a plain
/// objective or constraint C(x) and only x names are accepted.
class ExpressionConstraint final : public UncertainConstraintImpl<ExpressionConstraint> {
 public:
  /// Compiles `text` for x of length `num_decision` (at least 1) and xi of
  /// length `num_uncertain` (at least 0). Fails with the compiler's
  /// invalid-argument status (empty field: the caller prefixes the JSON
  /// pointer of the text) on a syntax error, unknown name, out-of-range
  /// index or exceeded limit.
  static StatusOr<std::unique_ptr<ExpressionConstraint>> Create(std::string text, int num_decision,
                                                                int num_uncertain,
                                                                const ExpressionLimits& limits = {});

  /// Always kExpression: lets serializers echo the text instead of numbers.
  ConstraintKind kind() const override { return ConstraintKind::kExpression; }

  /// Value, gradient and Hessian in x by one allocation-free forward pass
  /// over the compiled program (CompiledExpression::HessianInX) instead of
  /// nested AutoDiff: the NLP calls this once per scenario row.
  ConstraintHessianInX HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const override;
  /// Value and gradient in x by the same pass at first order.
  ConstraintGradientInX GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const override;
  /// ||grad_xi C|| and its derivatives in x by one allocation-free forward
  /// pass (CompiledExpression::GradientNormInX) instead of two or three
  /// nested AutoDiff levels: the gradient robust method's rows call this.
  drc::GradientNormInX GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                       bool with_hessian) const override;

  /// The formula exactly as given, for echoing back to clients.
  const std::string& text() const { return text_; }
  /// The compiled program (also tells which indices the formula reads).
  const CompiledExpression& compiled() const { return compiled_; }

 private:
  friend class UncertainConstraintImpl<ExpressionConstraint>;

  ExpressionConstraint(std::string text, CompiledExpression compiled, int num_decision, int num_uncertain);

  template <typename T>
  T DoEvalGeneric(const VectorX<T>& x, const VectorX<T>& xi) const {
    return compiled_.Evaluate(x, xi);
  }

  std::string text_;
  CompiledExpression compiled_;
};

}  // namespace drc
