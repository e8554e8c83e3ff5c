#pragma once

#include <cmath>
#include <memory>

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

/// The decision function of a Gaussian-kernel SVM, evaluated at s = x + xi:
///
///   C(x, xi) = sum_l c_l exp(-gamma ||s_l - s||^2) + b.
///
/// The uncertainty adds to the decision, so n == m == the dimension d of the
/// support vectors. Its RKHS norm ||C||_H = sqrt(c' K c) is what the
/// `rkhs_norm` robust counterpart charges per unit of radius, so it is
/// computed once here rather than per request. Immutable; safe to share.
class SvmConstraint final : public UncertainConstraintImpl<SvmConstraint> {
 public:
  /// `support_vectors` is L x d (one support vector s_l per row),
  /// `coefficients` has length L (the dual coefficients c_l, labels folded
  /// in), `intercept` is b and `gamma` > 0 the kernel's inverse width in
  /// 1 / (units of s)^2. Fails with kInvalidArgument at field
  /// "/support_vectors" (no rows or no columns), "/support_vectors/l/k"
  /// (non-finite entry), "/coefficients" (length differs from L),
  /// "/coefficients/l" (non-finite), "/intercept" (non-finite) or "/gamma"
  /// (not finite and positive).
  static StatusOr<std::unique_ptr<SvmConstraint>> Create(Eigen::MatrixXd support_vectors,
                                                         Eigen::VectorXd coefficients,
                                                         double intercept, double gamma);

  /// Always ConstraintKind::kSvm.
  ConstraintKind kind() const override { return ConstraintKind::kSvm; }
  /// Returns this object (the robust counterparts need the kernel expansion).
  const SvmConstraint* AsSvm() const override { return this; }

  /// L x d, one support vector per row.
  const Eigen::MatrixXd& support_vectors() const { return support_vectors_; }
  /// Length L: the weight c_l of each support vector's kernel.
  const Eigen::VectorXd& coefficients() const { return coefficients_; }
  /// b, in the units of C.
  double intercept() const { return intercept_; }
  /// gamma in k(a, b) = exp(-gamma ||a - b||^2); always > 0.
  double gamma() const { return gamma_; }
  /// The same kernel's width sigma in exp(-||a - b||^2 / (2 sigma^2)), the
  /// parameterization of the kernel method's Gaussian kernel
  /// (solvers/kernel/gaussian_kernel.h): 1 / sqrt(2 gamma).
  double bandwidth() const { return 1.0 / std::sqrt(2.0 * gamma_); }
  /// sqrt(c' K c) with K_ij = exp(-gamma ||s_i - s_j||^2): the norm of
  /// C - b in the kernel's RKHS. K is positive semidefinite, so a negative
  /// c' K c can only be round-off and is reported as 0.
  double RkhsNorm() const { return rkhs_norm_; }

  /// Value, gradient and Hessian in x in closed form, with k_l the kernel of
  /// support vector l and s = x + xi: grad = -2 gamma sum_l c_l k_l (s - s_l),
  /// Hess = sum_l c_l k_l (4 gamma^2 (s - s_l)(s - s_l)' - 2 gamma I). The
  /// NLP calls this per scenario row, where nested AutoDiff over L kernels
  /// would allocate per operation; the value is bitwise the double Eval's.
  ConstraintHessianInX HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const override;
  /// Value and gradient in x, the first-order half of HessianInX.
  ConstraintGradientInX GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const override;

  /// C(x, xi); `x` and `xi` must both have length d.
  template <typename T>
  T DoEvalGeneric(const VectorX<T>& x, const VectorX<T>& xi) const {
    using std::exp;
    const int dimension = static_cast<int>(support_vectors_.cols());
    VectorX<T> point(dimension);
    for (int k = 0; k < dimension; ++k) point[k] = x[k] + xi[k];
    const T minus_gamma = Constant<T>(-gamma_);
    T sum = Constant<T>(intercept_);
    for (int l = 0; l < support_vectors_.rows(); ++l) {
      T squared_distance = Constant<T>(0);
      for (int k = 0; k < dimension; ++k) {
        const T difference = point[k] - Constant<T>(support_vectors_(l, k));
        squared_distance += difference * difference;
      }
      const T kernel = exp(minus_gamma * squared_distance);
      sum += Constant<T>(coefficients_[l]) * kernel;
    }
    return sum;
  }

 private:
  SvmConstraint(Eigen::MatrixXd support_vectors, Eigen::VectorXd coefficients, double intercept,
                double gamma);

  // The shared pass of HessianInX and GradientInX: returns C and fills
  // `gradient` (length d) and, when non-null, the lower triangle of
  // `hessian` (d x d).
  double AccumulateDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& xi, Eigen::VectorXd* gradient,
                               Eigen::MatrixXd* hessian) const;

  Eigen::MatrixXd support_vectors_;
  Eigen::VectorXd coefficients_;
  double intercept_;
  double gamma_;
  double rkhs_norm_ = 0;
};

}  // namespace drc
