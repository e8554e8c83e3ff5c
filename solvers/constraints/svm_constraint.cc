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

}  // namespace drc
