#pragma once

#include <memory>
#include <optional>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"
#include "solvers/nlp/solve_status.h"
#include "solvers/robust/kernel_majorant.h"
#include "solvers/robust/robust_method.h"

namespace drc {

class NlpBackend;

/// The robust counterpart g(x) at one decision x, with its parts.
struct RobustEvaluation {
  double robust_value = 0;    ///< g(x); the constraint holds robustly when <= 0
  double scenario_value = 0;  ///< max_j C(x, xi_j)
  double regularizer = 0;     ///< robust_value - scenario_value (the tightening)
  int argmax_scenario = 0;    ///< j attaining scenario_value (0-based)
  Eigen::VectorXd gradient;   ///< dg/dx, length n (an envelope gradient for kernel)
  /// Kernel method only: the verdict of the majorant solve and its certificate.
  SolveStatus kernel_status = SolveStatus::kOptimal;
  std::optional<KernelCertificate> certificate;
};

/// For a linear constraint a.x + g.xi - b: every method reduces to a.x <= b'.
struct LinearTighteningResult {
  Eigen::VectorXd a;
  double b_tightened = 0;
  /// Kernel method: how the majorant solve at x = 0 ended; when not
  /// optimal, b_tightened is the conservative constant-majorant bound.
  SolveStatus kernel_status = SolveStatus::kOptimal;
};

/// The robust counterpart of one uncertain constraint over one scenario set
/// (scenario, gradient, kernel or rkhs_norm; see RobustMethodKind for each
/// g(x)). Immutable once created; Evaluate may be called
/// from one thread at a time per NlpBackend.
class RobustCounterpart {
 public:
  /// Validates and precomputes (kernel basis, RKHS norm). `scenarios` is
  /// N x m with m == constraint->num_uncertain(), N >= 1. Fields in errors:
  /// "/scenarios", "/method/...".
  static StatusOr<RobustCounterpart> Create(std::shared_ptr<const UncertainConstraint> constraint,
                                            Eigen::MatrixXd scenarios, RobustMethod method);

  /// g(x) and its parts; `x` of length n. The kernel method solves its
  /// majorant program on `backend` (a fresh one if null).
  StatusOr<RobustEvaluation> Evaluate(const Eigen::VectorXd& x, NlpBackend* backend = nullptr) const;

  /// The closed form a.x <= b' of a linear constraint (b' = -g(0), since
  /// g(x) = a.x + g(0) for a linear C), computed once at Create; null for
  /// other constraints.
  const LinearTighteningResult* linear_closed_form() const {
    return linear_closed_form_ ? &*linear_closed_form_ : nullptr;
  }

  const UncertainConstraint& constraint() const { return *constraint_; }
  const std::shared_ptr<const UncertainConstraint>& shared_constraint() const { return constraint_; }
  const Eigen::MatrixXd& scenarios() const { return scenarios_; }
  const RobustMethod& method() const { return method_; }
  /// The kernel method's basis (null for other methods).
  const KernelBasis* kernel_basis() const { return kernel_basis_ ? &*kernel_basis_ : nullptr; }
  /// eps * ||C||_H for rkhs_norm (0 otherwise): a constant tightening.
  double rkhs_tightening() const { return rkhs_tightening_; }
  /// C(x, z_s) at every support point of the kernel basis.
  Eigen::VectorXd ConstraintAtSupport(const Eigen::VectorXd& x) const;

 private:
  RobustCounterpart() = default;

  std::shared_ptr<const UncertainConstraint> constraint_;
  Eigen::MatrixXd scenarios_;
  RobustMethod method_;
  std::optional<KernelBasis> kernel_basis_;
  double rkhs_tightening_ = 0;
  std::optional<LinearTighteningResult> linear_closed_form_;
};

}  // namespace drc
