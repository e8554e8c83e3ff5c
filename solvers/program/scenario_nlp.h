#pragma once

#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/nlp/nonlinear_program.h"
#include "solvers/program/constraint_blocks.h"
#include "solvers/program/scenario_program.h"

namespace drc {

/// The NLP of a ScenarioProgram. Variables w = [x (n) | auxiliaries]; the
/// auxiliaries are one epigraph variable s per gradient constraint and
/// (f0, beta, tau) per kernel constraint (beta = L' alpha, see KernelBasis);
/// LayOutConstraint gives each constraint's rows and auxiliaries. Keeps
/// references into `program`, which must outlive it.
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
  /// One pass over the rows: each value comes with its gradient.
  bool ConstraintsAndJacobian(const Eigen::VectorXd& w, Eigen::VectorXd* values, double* jacobian) const override;
  bool HessianValues(const Eigen::VectorXd& w, double objective_factor, const Eigen::VectorXd& multipliers,
                     double* values) const override;

  /// The kernel method's ||beta|| - tau <= 0 rows.
  std::vector<SecondOrderConeRow> SecondOrderConeRows() const override;

  const std::vector<RowBlock>& blocks() const { return blocks_; }

  /// Where one program constraint lies in the NLP: its rows and its
  /// auxiliary variables, each a consecutive range.
  struct ConstraintSpan {
    int first_row = 0, num_rows = 0;
    int first_auxiliary = 0, num_auxiliaries = 0;
  };
  /// The span of program constraint `index` (0 <= index < the program's
  /// constraint count; kInternal otherwise).
  StatusOr<ConstraintSpan> SpanOf(int index) const;

  // Parameters a repeated solve (an MPC step) changes without changing the
  // structure, so that one Ipopt setup and warm start serve every solve.
  // Failures are kInternal: they are the caller's programming errors.

  /// Replaces program constraint `index` (robust) by `constraint`, which must
  /// lay out to the same structure (SameStructure for every block, as many
  /// auxiliaries: same method, scenario and support counts, variables); the
  /// auxiliaries keep their bounds and starts. `constraint.robust` must
  /// outlive this. A failed update leaves the program as it was.
  Status UpdateRobustConstraint(int index, const ProgramConstraint& constraint);
  /// Sets the bounds of plain constraint `index` (one row; linear rows keep
  /// their coefficients, so this moves the right-hand side).
  Status SetPlainBounds(int index, double lower, double upper);
  /// Bounds of the n decision variables.
  Status SetVariableBounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
  /// c and the constant of a quadratic objective (H stays).
  Status SetObjectiveLinear(const Eigen::VectorXd& linear, double constant);
  /// Starting point of the n decision variables for a cold start. The
  /// auxiliaries of Kernel DRC constraints then start from it too (see
  /// InitialGuess).
  Status SetInitialGuess(const Eigen::VectorXd& initial);

  /// Sets the auxiliaries of program constraint `index`, if it is a Kernel
  /// DRC constraint, to the constant majorant of its decision variables in
  /// `*w`: f0 = max_s C(x, z_s) + kConstantMajorantMargin at its current
  /// support points, beta = 0 (tau keeps its value). That satisfies every
  /// majorant row, and h(xi_j) + eps tau <= 0 too whenever C is below
  /// -eps tau at every support point. No-op for other constraints; kInternal
  /// for an index out of range or a `w` of the wrong size.
  Status FitConstantMajorant(int index, Eigen::VectorXd* w) const;
  /// The largest violation of program constraint `index`'s rows at `w`
  /// (0 when it holds); kInternal as FitConstantMajorant.
  StatusOr<double> RowViolation(int index, const Eigen::VectorXd& w) const;

 private:
  void AppendAuxiliaries(const AuxiliaryVariables& auxiliaries);
  /// Constraint `position`'s blocks [first_block, end_block) and auxiliary
  /// variables [first_auxiliary, end_auxiliary).
  struct ConstraintRange {
    size_t first_block = 0, end_block = 0;
    int first_auxiliary = 0, end_auxiliary = 0;
  };
  ConstraintRange RangeOf(size_t position) const;
  /// The rows' values into `values` and their Jacobian entries into
  /// `jacobian` (JacobianStructure order); either may be null.
  void EvaluateRows(const Eigen::VectorXd& w, Eigen::VectorXd* values, double* jacobian) const;
  /// EvaluateRows for blocks [first_block, end_block) only: their rows of
  /// `values` (already sized) and their Jacobian entries from `jacobian` on.
  void EvaluateBlocks(size_t first_block, size_t end_block, const Eigen::VectorXd& w, Eigen::VectorXd* values,
                      double* jacobian) const;

  const ScenarioProgram& program_;
  Eigen::VectorXd lower_, upper_, initial_, linear_;
  double constant_ = 0;
  std::vector<RowBlock> blocks_;
  // Per program constraint: its first block and first auxiliary variable.
  std::vector<std::pair<size_t, int>> constraint_starts_;
  std::vector<int> objective_variables_;  // all of x, for an expression objective
  Eigen::VectorXd aux_lower_, aux_upper_, aux_initial_;
  int num_variables_ = 0;
  int num_rows_ = 0;
};

}  // namespace drc
