#include "solvers/constraints/linear_constraint.h"

namespace drc {

LinearConstraint::LinearConstraint(Eigen::VectorXd a, Eigen::VectorXd g, double b)
    : UncertainConstraintImpl(static_cast<int>(a.size()), static_cast<int>(g.size())),
      a_(std::move(a)), g_(std::move(g)), b_(b) {}

GradientNormInX LinearConstraint::GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd&,
                                                  bool with_hessian) const {
  const Eigen::Index n = x.size();
  drc::GradientNormInX out;
  out.grad_xi = g_;
  out.norm = g_.norm();
  out.mixed = Eigen::MatrixXd::Zero(g_.size(), n);
  out.grad_x = Eigen::VectorXd::Zero(n);
  if (with_hessian) out.hess_x = Eigen::MatrixXd::Zero(n, n);
  return out;
}

StatusOr<std::unique_ptr<LinearConstraint>> LinearConstraint::CreatePlain(Eigen::VectorXd a, double b) {
  StatusOr<std::unique_ptr<LinearConstraint>> constraint = Create(a, a, b);
  if (!constraint.ok()) return constraint.status();
  return std::unique_ptr<LinearConstraint>(new LinearConstraint(std::move(a), Eigen::VectorXd(), b));
}

StatusOr<std::unique_ptr<LinearConstraint>> LinearConstraint::Create(Eigen::VectorXd a, Eigen::VectorXd g,
                                                                     double b) {
  if (a.size() == 0) return Status::Invalid("/a", "must have at least one coefficient");
  if (!a.allFinite()) return Status::Invalid("/a", "coefficients must be finite");
  if (!g.allFinite()) return Status::Invalid("/g", "coefficients must be finite");
  if (!std::isfinite(b)) return Status::Invalid("/b", "must be finite");
  if (g.size() == 0) g = a;
  return std::unique_ptr<LinearConstraint>(new LinearConstraint(std::move(a), std::move(g), b));
}

}  // namespace drc
