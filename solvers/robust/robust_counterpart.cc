#include "solvers/robust/robust_counterpart.h"

#include <cmath>
#include <memory>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/constraints/svm_constraint.h"
#include "solvers/backend/nlp_backend.h"

namespace drc {

StatusOr<RobustCounterpart> RobustCounterpart::Create(std::shared_ptr<const UncertainConstraint> constraint,
                                                      Eigen::MatrixXd scenarios, RobustMethod method) {
  if (constraint == nullptr) return Status(StatusCode::kInternal, "no constraint");
  const int m = constraint->num_uncertain();
  if (scenarios.rows() < 1) return Status::Invalid("/scenarios", "must have at least one scenario");
  if (scenarios.cols() != m) {
    return Status::Invalid("/scenarios", "scenarios have " + std::to_string(scenarios.cols()) +
                                             " entries but the constraint's uncertainty has dimension " +
                                             std::to_string(m));
  }
  if (!scenarios.allFinite()) return Status::Invalid("/scenarios", "must be finite numbers");
  DRC_RETURN_IF_ERROR(method.Validate(m).WithFieldPrefix("/method"));
  RobustCounterpart counterpart;
  if (method.kind == RobustMethodKind::kRkhsNorm) {
    const SvmConstraint* svm = constraint->AsSvm();
    if (svm == nullptr) {
      return Status::Invalid("/method/name", "rkhs_norm applies to svm constraints only");
    }
    counterpart.rkhs_tightening_ = method.epsilon * svm->RkhsNorm();
  }
  if (method.kind == RobustMethodKind::kKernel) {
    StatusOr<KernelBasis> basis = KernelBasis::Create(scenarios, method);
    if (!basis.ok()) return basis.status();
    counterpart.kernel_basis_ = std::move(*basis);
  }
  counterpart.constraint_ = std::move(constraint);
  counterpart.scenarios_ = std::move(scenarios);
  counterpart.method_ = std::move(method);
  if (const LinearConstraint* linear = counterpart.constraint_->AsLinear()) {
    StatusOr<RobustEvaluation> at_zero = counterpart.Evaluate(Eigen::VectorXd::Zero(linear->num_decision()));
    if (!at_zero.ok()) {
      // At x = 0 only g.xi_j - b remains: a scenario made it overflow.
      if (!at_zero.status().field().empty()) return at_zero.status();
      return Status::Invalid("/scenarios", "make g.xi - b overflow; the tightened bound would not be finite");
    }
    if (!std::isfinite(at_zero->robust_value)) {
      return Status::Invalid("/method/epsilon", "makes the tightened bound b - max_j g.xi_j - epsilon ||g|| overflow");
    }
    counterpart.linear_closed_form_ = LinearTighteningResult{linear->a(), -at_zero->robust_value, at_zero->kernel_status};
  }
  return counterpart;
}

Eigen::VectorXd RobustCounterpart::ConstraintAtSupport(const Eigen::VectorXd& x) const {
  const Eigen::MatrixXd& support = kernel_basis_->support_points;
  Eigen::VectorXd values(support.rows());
  for (Eigen::Index s = 0; s < support.rows(); ++s) values[s] = constraint_->Eval(x, support.row(s).transpose());
  return values;
}

StatusOr<RobustEvaluation> RobustCounterpart::Evaluate(const Eigen::VectorXd& x, NlpBackend* backend) const {
  if (x.size() != constraint_->num_decision()) {
    return Status::Invalid("", "x has " + std::to_string(x.size()) + " entries but the constraint expects " +
                                   std::to_string(constraint_->num_decision()));
  }
  if (!x.allFinite()) return Status::Invalid("", "x must be finite");
  RobustEvaluation out;
  out.scenario_value = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < scenarios_.rows(); ++j) {
    const double value = constraint_->Eval(x, scenarios_.row(j).transpose());
    if (value > out.scenario_value) {
      out.scenario_value = value;
      out.argmax_scenario = j;
    }
  }
  if (!std::isfinite(out.scenario_value)) return Status::Invalid("", "the constraint is not finite at x");
  out.gradient = EvalGradients(*constraint_, x, scenarios_.row(out.argmax_scenario).transpose()).grad_x;

  switch (method_.kind) {
    case RobustMethodKind::kScenario:
      break;
    case RobustMethodKind::kRkhsNorm:
      out.regularizer = rkhs_tightening_;
      break;
    case RobustMethodKind::kGradient: {
      double largest = -1;
      Eigen::VectorXd largest_gradient;
      for (int l = 0; l < scenarios_.rows(); ++l) {
        GradientNormInX norm = EvalGradientNorm(*constraint_, x, scenarios_.row(l).transpose(), false);
        if (norm.norm > largest) {
          largest = norm.norm;
          largest_gradient = std::move(norm.grad_x);
        }
      }
      out.regularizer = method_.epsilon * largest;
      out.gradient += method_.epsilon * largest_gradient;
      break;
    }
    case RobustMethodKind::kKernel: {
      std::unique_ptr<NlpBackend> local;
      if (backend == nullptr) local = std::make_unique<NlpBackend>();
      NlpBackend* used = backend != nullptr ? backend : local.get();
      const Eigen::VectorXd at_support = ConstraintAtSupport(x);
      // The scenarios' values are finite (checked above), so a non-finite
      // value is at a grid point: the margin took the box where C overflows.
      for (Eigen::Index s = 0; s < at_support.size(); ++s) {
        if (!std::isfinite(at_support[s])) {
          return Status::Invalid("/method/grid/margin",
                                 "puts support point " + std::to_string(s) +
                                     " where the constraint is not finite at x; use a smaller margin");
        }
      }
      KernelMajorantSolution majorant;
      DRC_RETURN_IF_ERROR(SolveKernelMajorant(*kernel_basis_, at_support, used, &majorant));
      out.kernel_status = majorant.status;
      out.regularizer = majorant.value - out.scenario_value;
      // Envelope theorem: dV/dx = sum_s mu_s grad_x C(x, z_s).
      out.gradient = Eigen::VectorXd::Zero(x.size());
      for (Eigen::Index s = 0; s < at_support.size(); ++s) {
        if (majorant.support_multipliers[s] > 1e-12) {
          out.gradient += majorant.support_multipliers[s] *
                          EvalGradients(*constraint_, x, kernel_basis_->support_points.row(s).transpose()).grad_x;
        }
      }
      KernelCertificate certificate;
      certificate.f0 = majorant.f0;
      certificate.alpha = majorant.alpha;
      certificate.bandwidth = kernel_basis_->bandwidth;
      certificate.epsilon = kernel_basis_->epsilon;
      certificate.scenarios = scenarios_;
      certificate.support_points = kernel_basis_->support_points;
      certificate.rkhs_norm = majorant.rkhs_norm;
      out.certificate = std::move(certificate);
      break;
    }
  }
  out.robust_value = out.scenario_value + out.regularizer;
  return out;
}

}  // namespace drc
