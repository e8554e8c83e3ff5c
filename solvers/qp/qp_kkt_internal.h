#pragma once

// The KKT system of the interior-point method,
//   [ P + dI   A'    G'        ] [dx]   [rx]
//   [ A       -dI    0         ] [dy] = [ry]
//   [ G        0   -(W^2 + dI) ] [dz]   [rz]
// kept as one sparse quasi-definite matrix (upper triangle) whose pattern
// and fill-reducing (AMD) ordering are analysed once at setup; an iteration
// only rewrites the W^2 block and factors again (QuasidefiniteLdl: LDL',
// no pivoting, which quasi-definiteness makes stable). The elimination order exploits the
// structure it is given: rows of G touching few variables (the scenario
// rows of one MPC stage) are eliminated at the cost of their own width, a
// cone's block only couples to its own variables, and the dynamics' band
// gives a factor of the horizon's length rather than its square. The
// regularization d is undone by iterative refinement against the true
// matrix.

#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "solvers/qp/cone_algebra_internal.h"
#include "solvers/qp/conic_qp.h"
#include "solvers/qp/quasidefinite_ldl.h"

namespace drc {

class ConicQpKkt {
 public:
  /// Analyses the pattern of `problem` (whose matrices keep this pattern for
  /// the object's life).
  ConicQpKkt(const ConicQp& problem, const qp_internal::ConeShape& shape, double regularization);

  /// Copies P, A and G's values (after an update) into the matrix.
  void LoadMatrices(const ConicQp& problem);
  /// Sets the cone block to -(W^2 + dI), or -(I + dI) when scaling is null,
  /// and factors. False when the matrix is not finite.
  bool Factor(const qp_internal::NesterovToddScaling* scaling);
  /// Solves for `rhs` (n + p + m entries) with `refinement_steps` rounds of
  /// iterative refinement against the unregularized matrix.
  void Solve(const ConicQp& problem, const qp_internal::NesterovToddScaling* scaling, const Eigen::VectorXd& rhs,
             int refinement_steps, Eigen::VectorXd* solution);

 private:
  int Position(int row, int col) const;
  /// The unregularized matrix times v.
  void Multiply(const ConicQp& problem, const qp_internal::NesterovToddScaling* scaling, const Eigen::VectorXd& v,
                Eigen::VectorXd* out) const;

  const qp_internal::ConeShape& shape_;
  int n_ = 0, p_ = 0, m_ = 0;
  double regularization_ = 0;
  Eigen::SparseMatrix<double> matrix_;  // upper triangle
  QuasidefiniteLdl factor_;
  // Positions in matrix_'s values: per stored entry of P (-1 below the
  // diagonal), A and G in their storage order; the first n and next p
  // diagonals; per cone-block entry (row, col) in a fixed order.
  std::vector<int> p_positions_, a_positions_, g_positions_;
  std::vector<int> variable_diagonal_, equality_diagonal_;
  struct ConeEntry {
    int position, block_start, i, j, cone;
  };
  std::vector<ConeEntry> cone_entries_;
};

}  // namespace drc
