#pragma once

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

/// C(x, xi) = a.x + g.xi - b. With g empty at creation it defaults to a
/// (the uncertainty adds to the decision, as in x + xi).
class LinearConstraint final : public UncertainConstraintImpl<LinearConstraint> {
 public:
  /// Fails (field "a", "g" or "b") on empty `a` or non-finite numbers.
  static StatusOr<std::unique_ptr<LinearConstraint>> Create(Eigen::VectorXd a, Eigen::VectorXd g,
                                                            double b);

  /// a.x - b with no uncertainty (m = 0), for plain constraints.
  static StatusOr<std::unique_ptr<LinearConstraint>> CreatePlain(Eigen::VectorXd a, double b);

  ConstraintKind kind() const override { return ConstraintKind::kLinear; }
  const LinearConstraint* AsLinear() const override { return this; }
  /// grad_xi C = g whatever x is: r = ||g|| with zero grad_x and hess_x
  /// (and mixed), in closed form.
  drc::GradientNormInX GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                       bool with_hessian) const override;

  const Eigen::VectorXd& a() const { return a_; }  ///< length n
  const Eigen::VectorXd& g() const { return g_; }  ///< length m
  double b() const { return b_; }

  template <typename T>
  T DoEvalGeneric(const VectorX<T>& x, const VectorX<T>& xi) const {
    T sum = Constant<T>(-b_);
    for (int i = 0; i < a_.size(); ++i) sum += x[i] * Constant<T>(a_[i]);
    for (int k = 0; k < g_.size(); ++k) sum += xi[k] * Constant<T>(g_[k]);
    return sum;
  }

 private:
  LinearConstraint(Eigen::VectorXd a, Eigen::VectorXd g, double b);

  Eigen::VectorXd a_;
  Eigen::VectorXd g_;
  double b_;
};

}  // namespace drc
