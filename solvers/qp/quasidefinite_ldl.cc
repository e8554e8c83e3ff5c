#include "solvers/qp/quasidefinite_ldl.h"

#include <algorithm>
#include <cmath>

#include <Eigen/OrderingMethods>

namespace drc {
namespace {

// Pivots below this in magnitude (or of the wrong sign) are regularized to
// kDynamicDelta, the values an interior-point KKT system tolerates.
constexpr double kDynamicEpsilon = 1e-13;
constexpr double kDynamicDelta = 2e-7;

}  // namespace

void QuasidefiniteLdl::Analyse(const Eigen::SparseMatrix<double>& upper, std::vector<int> signs) {
  size_ = static_cast<int>(upper.rows());
  const int nonzeros = static_cast<int>(upper.nonZeros());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> ordering;
  Eigen::AMDOrdering<int>()(upper.selfadjointView<Eigen::Upper>(), ordering);
  // ordering.indices()[k] is the original index eliminated k-th.
  permutation_.assign(static_cast<size_t>(size_), 0);
  std::vector<int> position(static_cast<size_t>(size_));
  for (int k = 0; k < size_; ++k) {
    permutation_[static_cast<size_t>(k)] = ordering.indices()[k];
    position[static_cast<size_t>(ordering.indices()[k])] = k;
  }
  signs_.resize(static_cast<size_t>(size_));
  for (int i = 0; i < size_; ++i) signs_[static_cast<size_t>(position[static_cast<size_t>(i)])] = signs[static_cast<size_t>(i)];

  // The permuted upper triangle: entry (i, j) goes to (min, max) of the new
  // indices. Count per column, then place; value_targets_ maps each
  // original value to its permuted slot.
  column_starts_.assign(static_cast<size_t>(size_ + 1), 0);
  for (int col = 0; col < size_; ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(upper, col); it; ++it) {
      const int a = position[static_cast<size_t>(it.row())], b = position[static_cast<size_t>(col)];
      ++column_starts_[static_cast<size_t>(std::max(a, b) + 1)];
    }
  }
  for (int col = 0; col < size_; ++col) column_starts_[static_cast<size_t>(col + 1)] += column_starts_[static_cast<size_t>(col)];
  std::vector<int> next(column_starts_.begin(), column_starts_.end() - 1);
  row_indices_.assign(static_cast<size_t>(nonzeros), 0);
  value_targets_.assign(static_cast<size_t>(nonzeros), 0);
  int k = 0;
  for (int col = 0; col < size_; ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(upper, col); it; ++it, ++k) {
      const int a = position[static_cast<size_t>(it.row())], b = position[static_cast<size_t>(col)];
      const int slot = next[static_cast<size_t>(std::max(a, b))]++;
      row_indices_[static_cast<size_t>(slot)] = std::min(a, b);
      value_targets_[static_cast<size_t>(k)] = slot;
    }
  }
  permuted_values_.assign(static_cast<size_t>(nonzeros), 0.0);

  // Elimination tree and the column counts of L.
  parent_.assign(static_cast<size_t>(size_), -1);
  std::vector<int> counts(static_cast<size_t>(size_), 0);
  work_flags_.assign(static_cast<size_t>(size_), -1);
  for (int col = 0; col < size_; ++col) {
    work_flags_[static_cast<size_t>(col)] = col;
    for (int p = column_starts_[static_cast<size_t>(col)]; p < column_starts_[static_cast<size_t>(col + 1)]; ++p) {
      int i = row_indices_[static_cast<size_t>(p)];
      while (i < col && work_flags_[static_cast<size_t>(i)] != col) {
        if (parent_[static_cast<size_t>(i)] == -1) parent_[static_cast<size_t>(i)] = col;
        ++counts[static_cast<size_t>(i)];
        work_flags_[static_cast<size_t>(i)] = col;
        i = parent_[static_cast<size_t>(i)];
      }
    }
  }
  l_column_starts_.assign(static_cast<size_t>(size_ + 1), 0);
  for (int i = 0; i < size_; ++i) {
    l_column_starts_[static_cast<size_t>(i + 1)] = l_column_starts_[static_cast<size_t>(i)] + counts[static_cast<size_t>(i)];
  }
  l_rows_.assign(static_cast<size_t>(l_column_starts_.back()), 0);
  l_values_.assign(static_cast<size_t>(l_column_starts_.back()), 0.0);
  diagonal_.assign(static_cast<size_t>(size_), 0.0);
  work_values_.assign(static_cast<size_t>(size_), 0.0);
  work_solve_.resize(size_);

  // Row k of L's pattern, in the order the up-looking solve must visit it
  // (the reach of column k's entries in the elimination tree, each path
  // stacked in reverse), and the slot each entry takes in its column: the
  // pattern is fixed, so Factor only does arithmetic.
  std::vector<int> pattern(static_cast<size_t>(size_)), next_slot(l_column_starts_.begin(), l_column_starts_.end() - 1);
  std::fill(work_flags_.begin(), work_flags_.end(), -1);
  row_starts_.assign(1, 0);
  row_columns_.clear();
  row_slots_.clear();
  row_columns_.reserve(l_rows_.size());
  row_slots_.reserve(l_rows_.size());
  for (int row = 0; row < size_; ++row) {
    int top = size_;
    work_flags_[static_cast<size_t>(row)] = row;
    for (int p = column_starts_[static_cast<size_t>(row)]; p < column_starts_[static_cast<size_t>(row + 1)]; ++p) {
      int i = row_indices_[static_cast<size_t>(p)];
      int length = 0;
      while (work_flags_[static_cast<size_t>(i)] != row) {
        pattern[static_cast<size_t>(length++)] = i;
        work_flags_[static_cast<size_t>(i)] = row;
        i = parent_[static_cast<size_t>(i)];
      }
      while (length > 0) pattern[static_cast<size_t>(--top)] = pattern[static_cast<size_t>(--length)];
    }
    for (; top < size_; ++top) {
      const int column = pattern[static_cast<size_t>(top)];
      const int slot = next_slot[static_cast<size_t>(column)]++;
      l_rows_[static_cast<size_t>(slot)] = row;
      row_columns_.push_back(column);
      row_slots_.push_back(slot);
    }
    row_starts_.push_back(static_cast<int>(row_columns_.size()));
  }
}

int QuasidefiniteLdl::Factor(const double* values) {
  for (size_t k = 0; k < value_targets_.size(); ++k) permuted_values_[static_cast<size_t>(value_targets_[k])] = values[k];
  int regularized = 0;
  // Up-looking: row k of L from a sparse triangular solve with the rows
  // above, over the pattern Analyse laid out.
  for (int k = 0; k < size_; ++k) {
    for (int p = column_starts_[static_cast<size_t>(k)]; p < column_starts_[static_cast<size_t>(k + 1)]; ++p) {
      work_values_[static_cast<size_t>(row_indices_[static_cast<size_t>(p)])] += permuted_values_[static_cast<size_t>(p)];
    }
    double d = work_values_[static_cast<size_t>(k)];
    work_values_[static_cast<size_t>(k)] = 0;
    for (int e = row_starts_[static_cast<size_t>(k)]; e < row_starts_[static_cast<size_t>(k + 1)]; ++e) {
      const int i = row_columns_[static_cast<size_t>(e)];
      const int slot = row_slots_[static_cast<size_t>(e)];
      const double yi = work_values_[static_cast<size_t>(i)];
      work_values_[static_cast<size_t>(i)] = 0;
      for (int p = l_column_starts_[static_cast<size_t>(i)]; p < slot; ++p) {
        work_values_[static_cast<size_t>(l_rows_[static_cast<size_t>(p)])] -= l_values_[static_cast<size_t>(p)] * yi;
      }
      const double l_ki = yi / diagonal_[static_cast<size_t>(i)];
      d -= l_ki * yi;
      l_values_[static_cast<size_t>(slot)] = l_ki;
    }
    const int sign = signs_[static_cast<size_t>(k)];
    if (!(sign * d > kDynamicEpsilon)) {
      d = sign * kDynamicDelta;
      ++regularized;
    }
    diagonal_[static_cast<size_t>(k)] = d;
  }
  return regularized;
}

void QuasidefiniteLdl::Solve(Eigen::VectorXd* rhs) const {
  Eigen::VectorXd& x = work_solve_;
  for (int i = 0; i < size_; ++i) x[i] = (*rhs)[permutation_[static_cast<size_t>(i)]];
  for (int j = 0; j < size_; ++j) {
    const double xj = x[j];
    for (int p = l_column_starts_[static_cast<size_t>(j)]; p < l_column_starts_[static_cast<size_t>(j + 1)]; ++p) {
      x[l_rows_[static_cast<size_t>(p)]] -= l_values_[static_cast<size_t>(p)] * xj;
    }
  }
  for (int j = 0; j < size_; ++j) x[j] /= diagonal_[static_cast<size_t>(j)];
  for (int j = size_ - 1; j >= 0; --j) {
    double xj = x[j];
    for (int p = l_column_starts_[static_cast<size_t>(j)]; p < l_column_starts_[static_cast<size_t>(j + 1)]; ++p) {
      xj -= l_values_[static_cast<size_t>(p)] * x[l_rows_[static_cast<size_t>(p)]];
    }
    x[j] = xj;
  }
  for (int i = 0; i < size_; ++i) (*rhs)[permutation_[static_cast<size_t>(i)]] = x[i];
}

}  // namespace drc
