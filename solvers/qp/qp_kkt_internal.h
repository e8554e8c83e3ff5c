#pragma once

// The KKT system of the interior-point method,
//   [ P + dI   A'    G'        ] [dx]   [rx]
//   [ A       -dI    0         ] [dy] = [ry]
//   [ G        0   -(W^2 + dI) ] [dz]   [rz].
// The narrow linear rows of G (W^2 diagonal there; at most
// kLargestEliminatedRow entries) are eliminated first,
// dz_l = W_l^-2 (G_l dx - rz_l), which leaves the reduced quasi-definite
//   [ P + G_l' W_l^-2 G_l + dI   A'    G_k'          ]
//   [ A                         -dI    0             ]
//   [ G_k                        0   -(W_k^2 + dI)   ]
// over x, y and the kept rows k: the wide linear rows (a kernel majorant's
// dense rows, whose elimination would square their width into the matrix
// and its conditioning) and the cones' rows. Its pattern and fill-reducing ordering are
// analysed once at setup, and each iteration only recomputes the values
// G_l' W_l^-2 G_l (each row adds its own width squared: the scenario rows
// of one MPC stage touch that stage's few states) and the cone blocks,
// then factors (QuasidefiniteLdl). A cone's block couples only to its own
// variables and the dynamics' band keeps the factor linear in the horizon.
// The regularization d and the elimination's rounding are undone by
// iterative refinement against the full, unregularized system.

#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "solvers/qp/cone_algebra_internal.h"
#include "solvers/qp/conic_qp.h"
#include "solvers/qp/quasidefinite_ldl.h"

namespace drc {

/// The products every interior-point iteration needs, by loops over the
/// stored entries (Eigen's sparse-times-dense products allocate a zeroed
/// temporary per call, which at these sizes costs more than the arithmetic).
struct ConicQpProducts {
  Eigen::VectorXd px;          ///< P x (P's upper triangle, mirrored)
  Eigen::VectorXd dual_terms;  ///< A'y + G'z
  Eigen::VectorXd ax;          ///< A x
  Eigen::VectorXd gx;          ///< G x
};

/// Fills `out` (resized) for `problem` at (x, y, z).
void ComputeProducts(const ConicQp& problem, const Eigen::Ref<const Eigen::VectorXd>& x,
                     const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::Ref<const Eigen::VectorXd>& z,
                     ConicQpProducts* out);

class ConicQpKkt {
 public:
  /// Analyses the pattern of `problem` (whose matrices keep this pattern for
  /// the object's life).
  ConicQpKkt(const ConicQp& problem, const qp_internal::ConeShape& shape, double regularization);

  /// Takes P, A and G's values (after an update).
  void LoadMatrices(const ConicQp& problem);
  /// Builds the reduced matrix for `scaling` (W = I when null) and factors
  /// it. False when a value is not finite.
  bool Factor(const qp_internal::NesterovToddScaling* scaling);
  /// The pivots the last Factor regularized (cancelled ones: duplicate
  /// rows, a zero Hessian), beyond the static regularization.
  int regularized_pivots() const { return regularized_pivots_; }
  /// Solves the full system for `rhs` (n + p + m entries) with up to
  /// `refinement_steps` rounds of iterative refinement.
  void Solve(const ConicQp& problem, const qp_internal::NesterovToddScaling* scaling, const Eigen::VectorXd& rhs,
             int refinement_steps, Eigen::VectorXd* solution);

 private:
  int Position(int row, int col) const;
  /// One solve with the factor, no refinement.
  void SolveOnce(const Eigen::VectorXd& rhs, Eigen::VectorXd* solution);
  /// The full unregularized matrix times v.
  void Multiply(const ConicQp& problem, const qp_internal::NesterovToddScaling* scaling, const Eigen::VectorXd& v,
                Eigen::VectorXd* out) const;

  int n_ = 0, p_ = 0, m_ = 0, linear_ = 0, kept_ = 0;
  // Per G row: its index in the reduced matrix, or -1 when eliminated.
  std::vector<int> reduced_index_;
  std::vector<int> eliminated_rows_;  // G rows eliminated, ascending
  std::vector<int> kept_rows_;        // G rows kept in the reduced matrix, ascending
  double regularization_ = 0;
  int regularized_pivots_ = 0;
  Eigen::SparseMatrix<double> matrix_;  // reduced, upper triangle, (n + p + kept) square
  QuasidefiniteLdl factor_;
  // G's eliminated rows by row (row i of linear_rows_ is G row
  // eliminated_rows_[i]) and their inverse weights W_l^-2 of the last Factor.
  Eigen::SparseMatrix<double, Eigen::RowMajor> linear_rows_;
  Eigen::VectorXd inverse_weights_;
  // Where values go in matrix_: P's stored entries (-1 below the diagonal),
  // A's, the kept rows of G (by G's storage order, -1 for eliminated rows),
  // the diagonals, each eliminated row's pairs (a <= b in row order), the
  // kept linear rows' diagonals, each cone block entry.
  std::vector<int> p_positions_, a_positions_, g_kept_positions_;
  std::vector<int> kept_linear_rows_, kept_linear_diagonal_;
  std::vector<int> variable_diagonal_, equality_diagonal_;
  std::vector<int> row_pair_starts_, row_pair_positions_;
  struct ConeEntry {
    int position, i, j, cone;
  };
  std::vector<ConeEntry> cone_entries_;
  std::vector<double> base_values_;  // P + dI, A, G_c, -dI: the part no scaling changes
  Eigen::VectorXd work_rhs_, work_solution_, refinement_, refinement_product_, correction_;
  mutable Eigen::VectorXd scaled_input_, scaled_;
  mutable ConicQpProducts products_;
};

}  // namespace drc
