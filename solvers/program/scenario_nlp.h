#pragma once

#include <vector>

#include <Eigen/Dense>

#include "solvers/nlp/nonlinear_program.h"
#include "solvers/program/scenario_program.h"

namespace drc {

/// A group of NLP rows sharing one shape:
///   row r = F_r(x_V) + L_r . w_A   with  lower_r <= row r <= upper_r,
/// where F_r is C(x_V, point_r) (kValue), scale * ||grad_xi C(x_V, point_r)||
/// (kGradientNorm), alpha' K alpha - tau^2 over V = (alpha, tau)
/// (kQuadraticNorm), or absent (kNone: a purely linear row).
struct RowBlock {
  enum class Function { kNone, kValue, kGradientNorm, kQuadraticNorm };
  Function function = Function::kNone;
  const UncertainConstraint* constraint = nullptr;  ///< kValue, kGradientNorm
  const Eigen::MatrixXd* gram = nullptr;            ///< kQuadraticNorm
  std::vector<int> variables;                       ///< V
  Eigen::MatrixXd points;                           ///< rows x m (kValue, kGradientNorm)
  double scale = 1;
  std::vector<int> linear_variables;                ///< A, disjoint from V
  Eigen::MatrixXd linear;                           ///< rows x |A|
  Eigen::VectorXd lower, upper;                     ///< per row
  int first_row = 0;

  int num_rows() const { return static_cast<int>(lower.size()); }
};

/// The NLP of a ScenarioProgram. Variables w = [x (n) | auxiliaries]; the
/// auxiliaries are one epigraph variable s per gradient constraint and
/// (f0, alpha, tau) per kernel constraint. Keeps references into `program`,
/// which must outlive it.
class ScenarioNlp final : public NonlinearProgram {
 public:
  explicit ScenarioNlp(const ScenarioProgram& program);

  int num_variables() const override { return num_variables_; }
  int num_constraints() const override { return num_rows_; }
  void Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
              Eigen::VectorXd* g_upper) const override;
  Eigen::VectorXd InitialGuess() const override;
  std::vector<SparseEntry> JacobianStructure() const override;
  std::vector<SparseEntry> HessianStructure() const override;
  bool Objective(const Eigen::VectorXd& w, double* value) const override;
  bool ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* gradient) const override;
  bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const override;
  bool JacobianValues(const Eigen::VectorXd& w, double* values) const override;
  bool HessianValues(const Eigen::VectorXd& w, double objective_factor, const Eigen::VectorXd& multipliers,
                     double* values) const override;

  const std::vector<RowBlock>& blocks() const { return blocks_; }

 private:
  void AddBlock(RowBlock block);
  void AddRobust(const ProgramConstraint& constraint);

  const ScenarioProgram& program_;
  std::vector<RowBlock> blocks_;
  std::vector<int> objective_variables_;  // all of x, for an expression objective
  Eigen::VectorXd aux_lower_, aux_upper_, aux_initial_;
  int num_variables_ = 0;
  int num_rows_ = 0;
};

}  // namespace drc
