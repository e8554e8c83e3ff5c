#pragma once

#include <memory>
#include <string>

#include "solvers/common/autodiff.h"
#include "solvers/constraints/derivative_results.h"

namespace drc {

/// The kinds of uncertain constraint the library knows.
enum class ConstraintKind { kLinear, kExpression, kSvm, kMlp };

/// Stable lower-case name of a kind ("linear", "expression", "svm", "mlp").
const char* ConstraintKindName(ConstraintKind kind);

class LinearConstraint;
class SvmConstraint;

/// An uncertain constraint C(x, xi) <= 0 with decision x in R^n and
/// uncertainty xi in R^m (m may be 0 for a plain constraint C(x) <= 0).
///
/// Every kind evaluates on double and on the nested AutoDiff scalars, so the
/// robust counterparts can take exact gradients, Hessians and the mixed
/// derivatives of grad_xi C. Implementations derive from
/// UncertainConstraintImpl<Derived> and write one `DoEvalGeneric<T>`.
/// Objects are immutable after construction and safe to share across
/// threads for evaluation.
class UncertainConstraint {
 public:
  virtual ~UncertainConstraint() = default;
  UncertainConstraint(const UncertainConstraint&) = delete;
  UncertainConstraint& operator=(const UncertainConstraint&) = delete;

  /// n: length of x the constraint expects.
  int num_decision() const { return num_decision_; }
  /// m: length of xi the constraint expects.
  int num_uncertain() const { return num_uncertain_; }
  virtual ConstraintKind kind() const = 0;

  /// C(x, xi). `x` must have length n and `xi` length m.
  double Eval(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const { return DoEval(x, xi); }
  /// C(x, xi) on AutoDiff, AutoDiff2 or AutoDiff3 (derivatives as seeded).
  template <typename T>
  T Eval(const VectorX<T>& x, const VectorX<T>& xi) const {
    static_assert(std::is_same_v<T, double> || std::is_same_v<T, AutoDiff> ||
                      std::is_same_v<T, AutoDiff2> || std::is_same_v<T, AutoDiff3>,
                  "UncertainConstraint evaluates on double and drc::AutoDiff{,2,3} only");
    return DoEval(x, xi);
  }

  /// Value, gradient and Hessian in x at (x, xi), xi fixed: what the NLP
  /// needs per scenario row. Exact; the default runs nested AutoDiff, and
  /// kinds with a faster exact evaluation override it.
  virtual ConstraintHessianInX HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const;
  /// Value and gradient in x at (x, xi), xi fixed; AutoDiff by default.
  virtual ConstraintGradientInX GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const;
  /// r(x) = ||grad_xi C(x, xi)|| with grad_xi C, its x-Jacobian (m x n),
  /// dr/dx and, with `with_hessian`, d2r/dx2 (n x n; left empty otherwise),
  /// xi fixed: the gradient regularizer's row, per scenario. Where r is
  /// below 1e-12 it is not differentiable and grad_x, hess_x are zero; with
  /// m = 0 everything is zero. Exact; the default runs nested AutoDiff
  /// (AutoDiffGradientNormInX), and kinds with a faster exact evaluation
  /// override it. (The type is spelled qualified in class scope, where the
  /// unqualified name is this function.)
  virtual drc::GradientNormInX GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                               bool with_hessian) const;

  /// This constraint as linear `a.x + g.xi - b`, or nullptr when it is not.
  virtual const LinearConstraint* AsLinear() const { return nullptr; }
  /// This constraint as an SVM decision function, or nullptr.
  virtual const SvmConstraint* AsSvm() const { return nullptr; }

 protected:
  UncertainConstraint(int num_decision, int num_uncertain)
      : num_decision_(num_decision), num_uncertain_(num_uncertain) {}

  virtual double DoEval(const VectorX<double>& x, const VectorX<double>& xi) const = 0;
  virtual AutoDiff DoEval(const VectorX<AutoDiff>& x, const VectorX<AutoDiff>& xi) const = 0;
  virtual AutoDiff2 DoEval(const VectorX<AutoDiff2>& x, const VectorX<AutoDiff2>& xi) const = 0;
  virtual AutoDiff3 DoEval(const VectorX<AutoDiff3>& x, const VectorX<AutoDiff3>& xi) const = 0;

 private:
  int num_decision_;
  int num_uncertain_;
};

/// Forwards every scalar's DoEval to `Derived::DoEvalGeneric<T>(x, xi)`,
/// which Derived must declare (it may be private if Derived befriends this).
template <typename Derived>
class UncertainConstraintImpl : public UncertainConstraint {
 protected:
  using UncertainConstraint::UncertainConstraint;

 private:
  double DoEval(const VectorX<double>& x, const VectorX<double>& xi) const final {
    return self().DoEvalGeneric(x, xi);
  }
  AutoDiff DoEval(const VectorX<AutoDiff>& x, const VectorX<AutoDiff>& xi) const final {
    return self().DoEvalGeneric(x, xi);
  }
  AutoDiff2 DoEval(const VectorX<AutoDiff2>& x, const VectorX<AutoDiff2>& xi) const final {
    return self().DoEvalGeneric(x, xi);
  }
  AutoDiff3 DoEval(const VectorX<AutoDiff3>& x, const VectorX<AutoDiff3>& xi) const final {
    return self().DoEvalGeneric(x, xi);
  }
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace drc
