#include "solvers/program/scenario_program.h"

#include <cmath>
#include <limits>

#include "solvers/program/scenario_nlp.h"

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kSatisfiedTolerance = 1e-6;

}  // namespace

ScenarioProgram::ScenarioProgram(int num_variables)
    : num_variables_(std::max(num_variables, 1)),
      lower_(Eigen::VectorXd::Constant(num_variables_, -kInfinity)),
      upper_(Eigen::VectorXd::Constant(num_variables_, kInfinity)),
      initial_(Eigen::VectorXd::Zero(num_variables_)),
      linear_(Eigen::VectorXd::Zero(num_variables_)) {}

Status ScenarioProgram::SetBounds(Eigen::VectorXd lower, Eigen::VectorXd upper) {
  if (lower.size() != num_variables_) return Status::Invalid("/lower", "must have one entry per variable");
  if (upper.size() != num_variables_) return Status::Invalid("/upper", "must have one entry per variable");
  for (int i = 0; i < num_variables_; ++i) {
    if (std::isnan(lower[i]) || lower[i] == kInfinity) return Status::Invalid("/lower/" + std::to_string(i), "must be a number below +infinity");
    if (std::isnan(upper[i]) || upper[i] == -kInfinity) return Status::Invalid("/upper/" + std::to_string(i), "must be a number above -infinity");
    if (lower[i] > upper[i]) return Status::Invalid("/upper/" + std::to_string(i), "is below the lower bound");
  }
  lower_ = std::move(lower);
  upper_ = std::move(upper);
  return Status();
}

Status ScenarioProgram::SetInitialGuess(Eigen::VectorXd initial) {
  if (initial.size() != num_variables_) return Status::Invalid("/initial", "must have one entry per variable");
  if (!initial.allFinite()) return Status::Invalid("/initial", "must be finite");
  initial_ = std::move(initial);
  return Status();
}

Status ScenarioProgram::SetQuadraticObjective(Eigen::MatrixXd hessian, Eigen::VectorXd linear, double constant) {
  if (hessian.rows() != num_variables_ || hessian.cols() != num_variables_) {
    return Status::Invalid("/H", "must be " + std::to_string(num_variables_) + " x " + std::to_string(num_variables_));
  }
  if (!hessian.allFinite()) return Status::Invalid("/H", "must be finite");
  if ((hessian - hessian.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1 + hessian.cwiseAbs().maxCoeff())) {
    return Status::Invalid("/H", "must be symmetric");
  }
  if (linear.size() == 0) linear = Eigen::VectorXd::Zero(num_variables_);
  if (linear.size() != num_variables_) return Status::Invalid("/c", "must have one entry per variable");
  if (!linear.allFinite()) return Status::Invalid("/c", "must be finite");
  if (!std::isfinite(constant)) return Status::Invalid("/constant", "must be finite");
  hessian_ = 0.5 * (hessian + hessian.transpose());
  linear_ = std::move(linear);
  constant_ = constant;
  objective_ = nullptr;
  return Status();
}

Status ScenarioProgram::SetObjective(std::shared_ptr<const UncertainConstraint> objective) {
  if (objective == nullptr) return Status(StatusCode::kInternal, "no objective");
  if (objective->num_uncertain() != 0) return Status::Invalid("/expr", "an objective has no uncertainty (xi)");
  if (objective->num_decision() != num_variables_) return Status::Invalid("/expr", "must be over all variables");
  objective_ = std::move(objective);
  hessian_.resize(0, 0);
  return Status();
}

StatusOr<std::vector<int>> ScenarioProgram::CheckVariables(std::vector<int> variables, int expected) const {
  if (variables.empty()) {
    if (expected != num_variables_) {
      return Status::Invalid("/variables", "the constraint is over " + std::to_string(expected) +
                                               " variables but the program has " + std::to_string(num_variables_) +
                                               "; list which ones");
    }
    for (int i = 0; i < num_variables_; ++i) variables.push_back(i);
    return variables;
  }
  if (static_cast<int>(variables.size()) != expected) {
    return Status::Invalid("/variables", "lists " + std::to_string(variables.size()) +
                                             " variables but the constraint is over " + std::to_string(expected));
  }
  std::vector<bool> seen(static_cast<size_t>(num_variables_), false);
  for (size_t k = 0; k < variables.size(); ++k) {
    const int v = variables[k];
    if (v < 0 || v >= num_variables_) {
      return Status::Invalid("/variables/" + std::to_string(k), "must be between 0 and " + std::to_string(num_variables_ - 1));
    }
    if (seen[static_cast<size_t>(v)]) return Status::Invalid("/variables/" + std::to_string(k), "is listed twice");
    seen[static_cast<size_t>(v)] = true;
  }
  return variables;
}

Status ScenarioProgram::AddRobustConstraint(RobustCounterpart counterpart, std::vector<int> variables) {
  return AddRobustConstraint(std::make_shared<const RobustCounterpart>(std::move(counterpart)), std::move(variables));
}

Status ScenarioProgram::AddRobustConstraint(std::shared_ptr<const RobustCounterpart> counterpart,
                                            std::vector<int> variables) {
  if (counterpart == nullptr) return Status(StatusCode::kInternal, "no counterpart");
  StatusOr<std::vector<int>> checked =
      CheckVariables(std::move(variables), counterpart->constraint().num_decision());
  if (!checked.ok()) return checked.status();
  ProgramConstraint constraint;
  constraint.robust = std::move(counterpart);
  constraint.variables = std::move(*checked);
  constraints_.push_back(std::move(constraint));
  return Status();
}

Status ScenarioProgram::AddPlainConstraint(std::shared_ptr<const UncertainConstraint> plain,
                                           std::vector<int> variables, bool equality) {
  if (plain == nullptr) return Status(StatusCode::kInternal, "no constraint");
  if (plain->num_uncertain() != 0) {
    return Status::Invalid("/scenarios", "a constraint with uncertainty needs scenarios");
  }
  StatusOr<std::vector<int>> checked = CheckVariables(std::move(variables), plain->num_decision());
  if (!checked.ok()) return checked.status();
  ProgramConstraint constraint;
  constraint.plain = std::move(plain);
  constraint.variables = std::move(*checked);
  constraint.equality = equality;
  constraints_.push_back(std::move(constraint));
  return Status();
}

Status SolveScenarioProgram(const ScenarioProgram& program, const SolverOptions& options, NlpBackend* backend,
                            ScenarioProgramResult* result) {
  const ScenarioNlp nlp(program);
  NlpSolution solution;
  DRC_RETURN_IF_ERROR(backend->Solve(nlp, options, nullptr, &solution));
  *result = ScenarioProgramResult{};
  result->status = solution.status;
  result->x = solution.w.head(program.num_variables());
  nlp.Objective(solution.w, &result->objective);
  result->iterations = solution.iterations;
  result->solve_time_ms = solution.solve_time_ms;
  result->backend_status = solution.backend_status;
  result->solver = solution.solver;
  result->kkt_residual = solution.kkt_residual;
  result->log = std::move(solution.log);
  // Report every constraint as its own robust counterpart at x, computed
  // afresh: the NLP's epigraph variables only bound it from above.
  for (const ProgramConstraint& constraint : program.constraints()) {
    Eigen::VectorXd x(constraint.variables.size());
    for (size_t k = 0; k < constraint.variables.size(); ++k) {
      x[static_cast<Eigen::Index>(k)] = result->x[constraint.variables[k]];
    }
    ProgramConstraintReport report;
    if (constraint.robust) {
      StatusOr<RobustEvaluation> evaluation = constraint.robust->Evaluate(x, backend);
      if (!evaluation.ok()) return evaluation.status();
      report.robust_value = evaluation->robust_value;
      report.evaluation = std::move(*evaluation);
    } else {
      report.robust_value = constraint.plain->Eval(x, Eigen::VectorXd());
    }
    const double violation = constraint.equality ? std::abs(report.robust_value) : report.robust_value;
    report.satisfied = violation <= kSatisfiedTolerance;
    result->constraints.push_back(std::move(report));
  }
  return Status();
}

}  // namespace drc
