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
//
// The factor is supernodal: consecutive columns (in elimination order)
// form a supernode when the pattern of the run's last column below the next
// column lies within that column's own pattern; a supernode is stored as
// one dense column-major block of the union of their patterns, so the
// arithmetic runs as dense matrix-vector and matrix-matrix products rather
// than one scattered entry at a time. Three kinds of runs qualify: a chain
// of the elimination tree (a dense block, Kernel DRC's majorant rows after
// f0 has coupled them), siblings that do not touch each other (a stage's
// scenario rows over the same variables, whose block between them is zero
// and stays zero), and a cone's block, whose pattern grows by one row (its
// own variable) per column. A supernode is at most kLargestSupernode
// columns wide and stores at most kLargestStoredRatio (1.5) entries per
// true entry of L, which bounds its zeros and the work buffers. The pivot
// order and the regularization are those of the scalar elimination; only
// the order of the additions differs.

#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

namespace drc {

class QuasidefiniteLdl {
 public:
  /// The widest supernode (columns), which bounds a run of siblings' zero
  /// block (its square) and the update panels (rows x this).
  static constexpr int kLargestSupernode = 64;

  /// Analyses the pattern of `upper` (square, upper triangle stored,
  /// compressed, every diagonal entry present); signs[i] is +1 or -1, the
  /// sign row i's pivot must have.
  void Analyse(const Eigen::SparseMatrix<double>& upper, std::vector<int> signs);

  /// Factors the analysed pattern with `values` (upper's valuePtr() order).
  /// Returns the number of pivots regularized (0 for a well-posed system).
  int Factor(const double* values);

  /// Solves in place for the last factored matrix.
  void Solve(Eigen::VectorXd* rhs) const;

  /// Entries of L below the diagonal that the elimination can make nonzero
  /// (the fill the ordering left), not counting the zero blocks between
  /// sibling columns that a supernode stores.
  int factor_nonzeros() const { return factor_nonzeros_; }

  /// The number of supernodes (columns of the factor grouped as one block).
  int supernodes() const { return static_cast<int>(first_column_.size()) - 1; }

 private:
  // One supernode's contribution to a later one: the rows of its pattern
  // (below its own columns) from `first` on, `columns` of which are columns
  // of `target`; their positions in target's block rows start at
  // target_positions_[positions] (consecutive when `contiguous`).
  struct Update {
    int target, first, columns, positions;
    bool contiguous;
  };

  int size_ = 0;
  int factor_nonzeros_ = 0;
  std::vector<int> permutation_;  // permuted index -> original
  std::vector<int> signs_;        // in permuted order
  // Supernode s: columns first_column_[s] .. first_column_[s + 1] - 1; its
  // rows (its own columns, then its pattern below them, ascending)
  // rows_[row_starts_[s] ..]; its block (rows x columns, column-major)
  // blocks_[block_starts_[s] ..].
  std::vector<int> first_column_, row_starts_, rows_, block_starts_;
  std::vector<double> blocks_;
  // Whether supernode s's columns are siblings (its own block is the
  // identity: L has no entries between them).
  std::vector<bool> independent_;
  std::vector<double> diagonal_;  // D, in permuted order
  // Where each of the input's values goes in blocks_.
  std::vector<int> value_targets_;
  std::vector<int> update_starts_;  // supernode s's updates: updates_[update_starts_[s] ..]
  std::vector<Update> updates_;
  std::vector<int> target_positions_;
  // Work buffers (sized in Analyse for the largest supernode).
  Eigen::VectorXd work_column_;
  Eigen::MatrixXd work_scaled_, work_panel_;
  mutable Eigen::VectorXd work_solve_, work_gather_;
};

}  // namespace drc
