#pragma once

// LDL' factorization of a sparse symmetric quasi-definite matrix (the
// interior-point method's KKT system), without pivoting: the ordering is
// chosen once (approximate minimum degree) from the pattern, and every
// later factorization of the same pattern reuses it. Each pivot's sign is
// known in advance (+ for primal variables, - for dual ones); a pivot that
// comes out tiny or of the wrong sign through cancellation (duplicate
// constraint rows, a zero Hessian) is replaced by a small one of the right
// sign (dynamic regularization), and the caller's iterative refinement
// against the true matrix removes the perturbation. Written here because
// Eigen's SimplicialLDLT fails on such pivots and no Debian package offers
// QDLDL.

#include <vector>

#include <Eigen/SparseCore>

namespace drc {

class QuasidefiniteLdl {
 public:
  /// Analyses the pattern of `upper` (square, upper triangle stored,
  /// compressed, every diagonal entry present); signs[i] is +1 or -1, the
  /// sign row i's pivot must have.
  void Analyse(const Eigen::SparseMatrix<double>& upper, std::vector<int> signs);

  /// Factors the analysed pattern with `values` (upper's valuePtr() order).
  /// Returns the number of pivots regularized (0 for a well-posed system).
  int Factor(const double* values);

  /// Solves in place for the last factored matrix.
  void Solve(Eigen::VectorXd* rhs) const;

  /// Entries of L below the diagonal (the fill the ordering left).
  int factor_nonzeros() const { return l_column_starts_.empty() ? 0 : l_column_starts_.back(); }

 private:
  int size_ = 0;
  std::vector<int> permutation_;  // permuted index -> original
  // The permuted upper triangle and where each original value goes.
  std::vector<int> column_starts_, row_indices_, value_targets_;
  std::vector<double> permuted_values_;
  std::vector<int> signs_;  // in permuted order
  // The factor: L strictly lower by columns, D.
  std::vector<int> parent_, l_column_starts_, l_rows_;
  std::vector<double> l_values_, diagonal_;
  // Row k of L: the columns of its entries in solve order (row_columns_
  // from row_starts_[k]) and each entry's slot in l_rows_/l_values_.
  std::vector<int> row_starts_, row_columns_, row_slots_;
  // Work arrays of Analyse and Factor.
  std::vector<double> work_values_;
  std::vector<int> work_flags_;
  mutable Eigen::VectorXd work_solve_;
};

}  // namespace drc
