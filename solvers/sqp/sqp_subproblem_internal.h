#pragma once

// The QP subproblem of one SQP iteration at a point w with multipliers:
//   minimize    0.5 d'Hd + grad f(w)'d
//   subject to  g_lower <= g(w) + J d <= g_upper   (equality rows into A)
//               w_lower <= w + d <= w_upper
//               (tau + d_tau, beta + d_beta) in SOC   for each cone row,
// laid out once per program structure as a ConicQp whose matrices keep one
// pattern (so the QP solver's analysis is reused), and filled per iteration.
// Also maps the QP's multipliers back to the NLP's (Ipopt's convention) and
// measures the NLP's KKT residual.

#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "solvers/nlp/ipopt_solver.h"
#include "solvers/nlp/nonlinear_program.h"
#include "solvers/qp/conic_qp.h"

namespace drc::sqp_internal {

/// The NLP's first-order data at one point.
struct PointEvaluation {
  Eigen::VectorXd w;
  double objective = 0;
  Eigen::VectorXd gradient;
  Eigen::VectorXd constraints;
  Eigen::VectorXd jacobian_values;  ///< in JacobianStructure order
};

/// Multipliers in the NLP's convention plus the cones' own duals.
struct Multipliers {
  Eigen::VectorXd constraints;  ///< lambda, one per row (a cone row: its z_t)
  Eigen::VectorXd bound_lower, bound_upper;
  std::vector<Eigen::VectorXd> cones;  ///< (z_t, z_beta) per cone row
};

/// The NLP's KKT measures at a point, in Ipopt's scaling.
struct KktMeasure {
  double stationarity = 0;
  double violation = 0;
  double complementarity = 0;
  double overall = 0;  ///< the max of the three
};

/// The fixed layout of one program's subproblem.
class SqpSubproblem {
 public:
  /// Reads the program's structure and bounds.
  explicit SqpSubproblem(const NonlinearProgram& program);

  /// True when `program` has the structure this was laid out for.
  bool Matches(const NonlinearProgram& program) const;
  /// Reads bounds again (they may change between solves of one structure).
  void ReadBounds(const NonlinearProgram& program);

  /// Evaluates f, grad f, g and J at w; false when a value is not finite.
  bool Evaluate(const NonlinearProgram& program, const Eigen::VectorXd& w, PointEvaluation* point) const;
  /// The convexified Hessian of the Lagrangian (cone rows left out: the QP
  /// holds them exactly), into the QP's P.
  bool FillHessian(const NonlinearProgram& program, const PointEvaluation& point, const Multipliers& multipliers,
                   double shift);
  /// The Lagrangian Hessian's values (HessianStructure order, before the
  /// convexification) of the last FillHessian.
  const Eigen::VectorXd& hessian_values() const { return hessian_values_; }
  /// The QP's vectors and constraint matrices at `point`.
  void FillConstraints(const PointEvaluation& point);
  /// The NLP multipliers from a QP solution.
  Multipliers MultipliersFrom(const ConicQpSolution& solution) const;
  /// The QP's duals (y of A's rows, z of G's) that `multipliers` stand for:
  /// the start of a QP whose solution should be near them.
  void QpDualsFrom(const Multipliers& multipliers, Eigen::VectorXd* y, Eigen::VectorXd* z) const;
  /// The zero multipliers, or those of a warm start.
  Multipliers InitialMultipliers(const NlpWarmStart* warm_start, const Eigen::VectorXd& w) const;

  /// The l1 infeasibility of `point` (cone rows measured exactly).
  double Infeasibility(const PointEvaluation& point) const;
  KktMeasure Measure(const PointEvaluation& point, const Multipliers& multipliers) const;

  ConicQp& qp() { return qp_; }
  int num_variables() const { return n_; }
  int num_rows() const { return m_; }
  /// Clips w into the variable bounds.
  void Clip(Eigen::VectorXd* w) const;

 private:
  int n_ = 0, m_ = 0;
  std::vector<SparseEntry> jacobian_structure_, hessian_structure_;
  std::vector<SecondOrderConeRow> cones_;
  Eigen::VectorXd w_lower_, w_upper_, g_lower_, g_upper_;
  std::vector<int> cone_of_row_;  // -1 or the cone index
  // QP layout: per NLP row its A row, or its G rows for the upper and lower
  // sides (-1 when absent); per variable its bound rows.
  std::vector<int> equality_row_, upper_row_, lower_row_, bound_upper_row_, bound_lower_row_;
  std::vector<int> cone_first_row_;
  // Where each Jacobian value goes: A's values, G's (upper side, lower side
  // negated); each Hessian value: P's values.
  std::vector<int> jacobian_in_a_, jacobian_in_g_upper_, jacobian_in_g_lower_, hessian_in_p_;
  // The Hessian's connected components (dense blocks for convexification).
  std::vector<std::vector<int>> components_;
  std::vector<std::vector<int>> component_positions_;  // P value positions, row-major upper of each block
  std::vector<int> diagonal_in_p_;
  Eigen::VectorXd hessian_values_;
  ConicQp qp_;
};

}  // namespace drc::sqp_internal
