#pragma once

// How one constraint of a ScenarioProgram becomes rows and auxiliary
// variables of its NLP. LayOutConstraint is a pure function of the
// constraint, so that ScenarioNlp builds its program with it and, when an
// MPC step swaps a constraint's data, lays the new data out the same way and
// compares structures; nothing is replayed under mode flags.

#include <vector>

#include <Eigen/Dense>

#include "solvers/program/scenario_program.h"

namespace drc {

/// A group of NLP rows sharing one shape:
///   row r = F_r(x_V) + L_r . w_A   with  lower_r <= row r <= upper_r,
/// where F_r is C(x_V, point_r) (kValue), scale * ||grad_xi C(x_V, point_r)||
/// (kGradientNorm), the smoothed norm sqrt(x_V'x_V + delta^2) of the kernel
/// method's beta (kNorm), or absent (kNone: a purely linear row).
struct RowBlock {
  enum class Function { kNone, kValue, kGradientNorm, kNorm };
  Function function = Function::kNone;
  /// kValue, kGradientNorm; not owned (the program's constraint).
  const UncertainConstraint* constraint = nullptr;
  std::vector<int> variables;                       ///< V, indices into w
  Eigen::MatrixXd points;                           ///< rows x m (kValue, kGradientNorm)
  double scale = 1;
  std::vector<int> linear_variables;                ///< A, indices into w, disjoint from V
  Eigen::MatrixXd linear;                           ///< rows x |A|
  Eigen::VectorXd lower, upper;                     ///< per row
  int first_row = 0;                                ///< the NLP row of row 0

  int num_rows() const { return static_cast<int>(lower.size()); }
};

/// True when `left` and `right` differ only in their data (points, scale,
/// coefficients, bounds): same function, variables, linear variables, row
/// count and point width, so one NLP structure serves both.
bool SameStructure(const RowBlock& left, const RowBlock& right);

/// `count` consecutive auxiliary variables of one constraint, with their
/// bounds and cold start.
struct AuxiliaryVariables {
  int first = 0;  ///< index into w
  int count = 0;
  double lower = 0, upper = 0, initial = 0;
};

/// The NLP rows and auxiliary variables of one program constraint.
struct ConstraintBlocks {
  /// Consecutive: block k + 1 starts at block k's first_row + num_rows().
  std::vector<RowBlock> blocks;
  /// Consecutive from the constraint's first auxiliary, in index order.
  std::vector<AuxiliaryVariables> auxiliaries;

  int num_rows() const;
  int num_auxiliaries() const;
};

/// Lays out `constraint` (plain or robust) with its rows from NLP row
/// `first_row` and its auxiliaries from variable `first_auxiliary`:
/// - plain linear a.x - b: one linear row; plain nonlinear: one kValue row
///   (equalities have lower = upper);
/// - robust with a linear closed form: one linear row a.x <= b_tightened;
/// - scenario: C(x, xi_j) <= 0, one row per scenario (rkhs_norm: <= -its
///   tightening);
/// - gradient: one epigraph variable s >= 0, C(x, xi_j) + s <= 0 and
///   eps ||grad_xi C(x, xi_l)|| - s <= 0;
/// - kernel: f0, beta (one per scenario) and tau >= 0; h(xi_j) + eps tau
///   <= 0, C(x, z_s) - h(z_s) <= 0 at the support points, ||beta|| - tau <= 0.
/// `start` holds the cold start of the constraint's variables (in the order
/// of constraint.variables); it only sets the auxiliaries' starts, and empty
/// leaves them at 0 (for a caller that keeps its own, such as an update:
/// the starts cost a gradient norm per scenario or C at every support point). Pure: the
/// blocks point at the constraint's UncertainConstraint, nothing else.
ConstraintBlocks LayOutConstraint(const ProgramConstraint& constraint, const Eigen::VectorXd& start, int first_row,
                                  int first_auxiliary);

/// A kernel constraint's blocks in LayOutConstraint's order: h(xi_j) + eps
/// tau <= 0, then C(x, z_s) - h(z_s) <= 0, then ||beta|| - tau <= 0; its
/// auxiliaries are f0, beta, tau in that order.
inline constexpr int kKernelMajorizesBlock = 1;

/// How far above the largest C(x, z_s) a constant majorant starts (f0 =
/// max_s C + this, beta = 0): strictly feasible for the majorant rows.
inline constexpr double kConstantMajorantMargin = 1e-3;

}  // namespace drc
