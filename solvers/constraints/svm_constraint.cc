#include "solvers/constraints/svm_constraint.h"

#include <algorithm>
#include <string>

namespace drc {

SvmConstraint::SvmConstraint(Eigen::MatrixXd support_vectors, Eigen::VectorXd coefficients,
                             double intercept, double gamma)
    : UncertainConstraintImpl(static_cast<int>(support_vectors.cols()),
                              static_cast<int>(support_vectors.cols())),
      support_vectors_(std::move(support_vectors)),
      coefficients_(std::move(coefficients)),
      intercept_(intercept),
      gamma_(gamma) {
  const Eigen::Index count = support_vectors_.rows();
  Eigen::MatrixXd kernel(count, count);
  for (Eigen::Index i = 0; i < count; ++i) {
    for (Eigen::Index j = 0; j < count; ++j) {
      kernel(i, j) = std::exp(-gamma_ * (support_vectors_.row(i) - support_vectors_.row(j)).squaredNorm());
    }
  }
  const double quadratic_form = coefficients_.dot(kernel * coefficients_);
  rkhs_norm_ = std::sqrt(std::max(0.0, quadratic_form));
}

StatusOr<std::unique_ptr<SvmConstraint>> SvmConstraint::Create(Eigen::MatrixXd support_vectors,
                                                               Eigen::VectorXd coefficients,
                                                               double intercept, double gamma) {
  if (support_vectors.rows() == 0) {
    return Status::Invalid("/support_vectors", "must have at least one support vector");
  }
  if (support_vectors.cols() == 0) {
    return Status::Invalid("/support_vectors", "support vectors must have at least one coordinate");
  }
  for (Eigen::Index l = 0; l < support_vectors.rows(); ++l) {
    for (Eigen::Index k = 0; k < support_vectors.cols(); ++k) {
      if (!std::isfinite(support_vectors(l, k))) {
        return Status::Invalid("/support_vectors/" + std::to_string(l) + "/" + std::to_string(k),
                               "must be finite");
      }
    }
  }
  if (coefficients.size() != support_vectors.rows()) {
    return Status::Invalid("/coefficients", "has " + std::to_string(coefficients.size()) +
                                                " entries but there are " +
                                                std::to_string(support_vectors.rows()) +
                                                " support vectors");
  }
  for (Eigen::Index l = 0; l < coefficients.size(); ++l) {
    if (!std::isfinite(coefficients[l])) {
      return Status::Invalid("/coefficients/" + std::to_string(l), "must be finite");
    }
  }
  if (!std::isfinite(intercept)) return Status::Invalid("/intercept", "must be finite");
  if (!std::isfinite(gamma) || gamma <= 0) {
    return Status::Invalid("/gamma", "must be positive and finite");
  }
  return std::unique_ptr<SvmConstraint>(
      new SvmConstraint(std::move(support_vectors), std::move(coefficients), intercept, gamma));
}

// The value repeats DoEvalGeneric<double> operation for operation, so it is
// bitwise the one Eval returns; the derivative sums factor the kernel's
// constants (-2 gamma, 4 gamma^2) out of the loop over support vectors.
double SvmConstraint::AccumulateDerivatives(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                            Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) const {
  const Eigen::Index dimension = support_vectors_.cols();
  const double minus_gamma = -gamma_;
  Eigen::VectorXd difference(dimension);
  gradient->setZero(dimension);
  if (hessian != nullptr) hessian->setZero(dimension, dimension);
  double sum = intercept_;
  double weight_sum = 0;
  for (Eigen::Index l = 0; l < support_vectors_.rows(); ++l) {
    double squared_distance = 0;
    for (Eigen::Index k = 0; k < dimension; ++k) {
      difference[k] = (x[k] + xi[k]) - support_vectors_(l, k);
      squared_distance += difference[k] * difference[k];
    }
    const double kernel = std::exp(minus_gamma * squared_distance);
    const double weight = coefficients_[l] * kernel;
    sum += weight;
    weight_sum += weight;
    *gradient += weight * difference;
    if (hessian != nullptr) {
      for (Eigen::Index column = 0; column < dimension; ++column) {
        const double scaled = weight * difference[column];
        for (Eigen::Index row = column; row < dimension; ++row) (*hessian)(row, column) += scaled * difference[row];
      }
    }
  }
  *gradient *= -2.0 * gamma_;
  if (hessian != nullptr) {
    const double outer_factor = 4.0 * gamma_ * gamma_;
    const double diagonal = -2.0 * gamma_ * weight_sum;
    for (Eigen::Index column = 0; column < dimension; ++column) {
      (*hessian)(column, column) = outer_factor * (*hessian)(column, column) + diagonal;
      for (Eigen::Index row = column + 1; row < dimension; ++row) {
        (*hessian)(row, column) *= outer_factor;
        (*hessian)(column, row) = (*hessian)(row, column);
      }
    }
  }
  return sum;
}

ConstraintHessianInX SvmConstraint::HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  ConstraintHessianInX out;
  out.value = AccumulateDerivatives(x, xi, &out.grad_x, &out.hess_x);
  return out;
}

ConstraintGradientInX SvmConstraint::GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  ConstraintGradientInX out;
  out.value = AccumulateDerivatives(x, xi, &out.grad_x, nullptr);
  return out;
}

}  // namespace drc
