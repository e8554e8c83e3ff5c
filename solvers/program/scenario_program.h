#pragma once

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/nlp/ipopt_solver.h"
#include "solvers/robust/robust_counterpart.h"

namespace drc {

/// One constraint of a ScenarioProgram: robust (a counterpart over its
/// scenarios) or plain (C(x) <= 0, or == 0 when `equality`).
struct ProgramConstraint {
  /// Shared: an MPC reuses one counterpart per time step across solves.
  std::shared_ptr<const RobustCounterpart> robust;
  std::shared_ptr<const UncertainConstraint> plain;
  /// Decision indices that the constraint's x1..xk refer to, in order.
  std::vector<int> variables;
  bool equality = false;
};

/// The description of a distributionally robust scenario program:
///   minimize f(x) over x in R^n with lower <= x <= upper,
///   subject to g_c(x_Vc) <= 0 for every robust constraint c (its robust
///   counterpart over its own scenarios and method) and plain constraints.
/// It holds no solver state; SolveScenarioProgram turns it into an NLP.
class ScenarioProgram {
 public:
  /// A program over `num_variables` >= 1 unbounded variables, objective 0.
  explicit ScenarioProgram(int num_variables);

  int num_variables() const { return num_variables_; }

  /// Box bounds (+-infinity allowed); lengths n, lower <= upper.
  Status SetBounds(Eigen::VectorXd lower, Eigen::VectorXd upper);
  /// Starting point, length n (clipped to the bounds when solving).
  Status SetInitialGuess(Eigen::VectorXd initial);
  /// f(x) = 0.5 x'Hx + c'x + constant; H n x n symmetric, c length n.
  Status SetQuadraticObjective(Eigen::MatrixXd hessian, Eigen::VectorXd linear, double constant);
  /// f(x) = objective(x) (a constraint object with no uncertainty, m = 0,
  /// over all n variables in order).
  Status SetObjective(std::shared_ptr<const UncertainConstraint> objective);
  /// Adds g(x_V) <= 0. `variables` empty means 0..n-1 (then k must be n).
  Status AddRobustConstraint(RobustCounterpart counterpart, std::vector<int> variables = {});
  /// The same for a shared counterpart (not null).
  Status AddRobustConstraint(std::shared_ptr<const RobustCounterpart> counterpart, std::vector<int> variables = {});
  /// Adds C(x_V) <= 0, or == 0 with `equality`; C must have m = 0.
  Status AddPlainConstraint(std::shared_ptr<const UncertainConstraint> constraint,
                            std::vector<int> variables = {}, bool equality = false);

  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& initial_guess() const { return initial_; }
  /// Quadratic objective data (H empty when the objective is an expression).
  const Eigen::MatrixXd& objective_hessian() const { return hessian_; }
  const Eigen::VectorXd& objective_linear() const { return linear_; }
  double objective_constant() const { return constant_; }
  const std::shared_ptr<const UncertainConstraint>& objective() const { return objective_; }
  const std::vector<ProgramConstraint>& constraints() const { return constraints_; }

 private:
  StatusOr<std::vector<int>> CheckVariables(std::vector<int> variables, int expected) const;

  int num_variables_;
  Eigen::VectorXd lower_, upper_, initial_;
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd linear_;
  double constant_ = 0;
  std::shared_ptr<const UncertainConstraint> objective_;
  std::vector<ProgramConstraint> constraints_;
};

/// One constraint's state at the returned x.
struct ProgramConstraintReport {
  double robust_value = 0;  ///< g(x_V) for robust, C(x_V) for plain
  bool satisfied = false;   ///< robust_value <= 1e-6 (|.| for equalities)
  std::optional<RobustEvaluation> evaluation;  ///< robust constraints only
};

/// What SolveScenarioProgram found.
struct ScenarioProgramResult {
  SolveStatus status = SolveStatus::kNumericalError;
  Eigen::VectorXd x;
  double objective = 0;
  std::vector<ProgramConstraintReport> constraints;  ///< in the order added
  int iterations = 0;         ///< the answering backend's iterations
  double solve_time_ms = 0;   ///< the NLP solve alone (both backends under "auto")
  std::string backend_status;
  std::string solver = "ipopt";  ///< the backend that answered: "ipopt" or "sqp"
  double kkt_residual = 0;    ///< the KKT residual that backend reached
  std::string log;            ///< the backend's log when options.print_level > 0
};

/// Builds the NLP (exact derivatives, sparse; gradient method through an
/// epigraph variable per constraint, kernel method through per-constraint
/// f0, alpha, tau) and solves it with `backend` as options.solver chooses;
/// the robust constraints' reports are evaluated with backend->ipopt().
/// Fails only when the program cannot be attempted; infeasibility is
/// result->status.
Status SolveScenarioProgram(const ScenarioProgram& program, const SolverOptions& options, NlpBackend* backend,
                            ScenarioProgramResult* result);

}  // namespace drc
