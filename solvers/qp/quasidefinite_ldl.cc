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

// An update panel with fewer multiply-adds than this is done by loops:
// below it a matrix product's setup costs more than its arithmetic.
constexpr int kSmallestProduct = 512;

// A column joins a supernode while the block would store at most this
// many entries per entry of L (the rest are zeros the products run over).
constexpr double kLargestStoredRatio = 1.5;

// A supernode's own columns are factored in panels this wide.
constexpr int kPanelWidth = 16;

// A supernode's rows below it are solved with a dense matrix-vector
// product from this many entries on.
constexpr int kSmallestDenseSolve = 32;

using ColumnBlock = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

}  // namespace

void QuasidefiniteLdl::Analyse(const Eigen::SparseMatrix<double>& upper, std::vector<int> signs) {
  size_ = static_cast<int>(upper.rows());
  const size_t size = static_cast<size_t>(size_);
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> ordering;
  Eigen::AMDOrdering<int>()(upper.selfadjointView<Eigen::Upper>(), ordering);
  // ordering.indices()[k] is the original index eliminated k-th.
  permutation_.assign(size, 0);
  std::vector<int> position(size);
  for (int k = 0; k < size_; ++k) {
    permutation_[static_cast<size_t>(k)] = ordering.indices()[k];
    position[static_cast<size_t>(ordering.indices()[k])] = k;
  }
  signs_.resize(size);
  for (size_t i = 0; i < size; ++i) signs_[static_cast<size_t>(position[i])] = signs[i];

  // The permuted lower triangle by rows: entry (a, b) of the input is
  // (max, min) of the new indices; row k's columns are
  // lower_columns[lower_starts[k] ..].
  std::vector<int> lower_starts(size + 1, 0);
  for (int col = 0; col < size_; ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(upper, col); it; ++it) {
      const int a = position[static_cast<size_t>(it.row())], b = position[static_cast<size_t>(col)];
      ++lower_starts[static_cast<size_t>(std::max(a, b) + 1)];
    }
  }
  for (size_t k = 0; k < size; ++k) lower_starts[k + 1] += lower_starts[k];
  std::vector<int> lower_columns(static_cast<size_t>(lower_starts.back()));
  {
    std::vector<int> next(lower_starts.begin(), lower_starts.end() - 1);
    for (int col = 0; col < size_; ++col) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(upper, col); it; ++it) {
        const int a = position[static_cast<size_t>(it.row())], b = position[static_cast<size_t>(col)];
        lower_columns[static_cast<size_t>(next[static_cast<size_t>(std::max(a, b))]++)] = std::min(a, b);
      }
    }
  }

  // Elimination tree and the column counts of L.
  std::vector<int> parent(size, -1), counts(size, 0), flags(size, -1);
  for (int row = 0; row < size_; ++row) {
    flags[static_cast<size_t>(row)] = row;
    for (int p = lower_starts[static_cast<size_t>(row)]; p < lower_starts[static_cast<size_t>(row + 1)]; ++p) {
      int i = lower_columns[static_cast<size_t>(p)];
      while (i < row && flags[static_cast<size_t>(i)] != row) {
        if (parent[static_cast<size_t>(i)] == -1) parent[static_cast<size_t>(i)] = row;
        ++counts[static_cast<size_t>(i)];
        flags[static_cast<size_t>(i)] = row;
        i = parent[static_cast<size_t>(i)];
      }
    }
  }
  // The pattern of each column of L below the diagonal, ascending: row k
  // holds the columns its lower-triangle entries reach in the tree.
  std::vector<int> column_starts(size + 1, 0);
  for (size_t i = 0; i < size; ++i) column_starts[i + 1] = column_starts[i] + counts[i];
  factor_nonzeros_ = column_starts.back();
  std::vector<int> column_rows(static_cast<size_t>(factor_nonzeros_));
  {
    std::vector<int> next(column_starts.begin(), column_starts.end() - 1);
    std::fill(flags.begin(), flags.end(), -1);
    for (int row = 0; row < size_; ++row) {
      flags[static_cast<size_t>(row)] = row;
      for (int p = lower_starts[static_cast<size_t>(row)]; p < lower_starts[static_cast<size_t>(row + 1)]; ++p) {
        for (int i = lower_columns[static_cast<size_t>(p)]; flags[static_cast<size_t>(i)] != row;
             i = parent[static_cast<size_t>(i)]) {
          flags[static_cast<size_t>(i)] = row;
          column_rows[static_cast<size_t>(next[static_cast<size_t>(i)]++)] = row;
        }
      }
    }
  }
  auto pattern_begin = [&](int col) { return column_rows.begin() + column_starts[static_cast<size_t>(col)]; };
  auto pattern_end = [&](int col) { return column_rows.begin() + column_starts[static_cast<size_t>(col + 1)]; };

  // Supernodes: column c joins the run before it when the pattern of the
  // run's last column below c is within c's own (the block stores the
  // union, with zeros where a column lacks a row). Equal patterns are a
  // chain (the last column's pattern holds c) or siblings (it does not);
  // a pattern that grows by a row per column is a cone's block, whose
  // columns each add their own variable. The growth allowed keeps the
  // stored zeros a small part of the block.
  first_column_.assign(1, 0);
  independent_.assign(1, true);
  auto pattern_size = [&](int col) { return static_cast<long>(pattern_end(col) - pattern_begin(col)); };
  long run_entries = size_ > 0 ? pattern_size(0) : 0;  // the run's true entries below its diagonal
  for (int col = 1; col < size_; ++col) {
    auto below = pattern_begin(col - 1);
    const bool chain = below != pattern_end(col - 1) && *below == col;
    if (chain) ++below;
    const long width = col + 1 - first_column_.back();
    const bool independent = independent_.back() && !chain;
    // What the block would store below its diagonal (a siblings' run skips
    // its zero triangle) against the entries L has there.
    const long stored = independent ? width * pattern_size(col) : width * pattern_size(col) + width * (width - 1) / 2;
    const bool joins = width <= kLargestSupernode &&
                       std::includes(pattern_begin(col), pattern_end(col), below, pattern_end(col - 1)) &&
                       stored <= kLargestStoredRatio * static_cast<double>(run_entries + pattern_size(col));
    if (!joins) {
      first_column_.push_back(col);
      independent_.push_back(true);
      run_entries = pattern_size(col);
    } else {
      independent_.back() = independent;
      run_entries += pattern_size(col);
    }
  }
  if (size_ > 0) {
    first_column_.push_back(size_);
  } else {
    independent_.clear();
  }
  const int supernodes = static_cast<int>(first_column_.size()) - 1;
  std::vector<int> supernode_of(size);
  row_starts_.assign(1, 0);
  block_starts_.assign(1, 0);
  rows_.clear();
  int widest = 1, tallest = 1, tallest_below = 1;
  for (int s = 0; s < supernodes; ++s) {
    const int first = first_column_[static_cast<size_t>(s)], last = first_column_[static_cast<size_t>(s + 1)];
    for (int col = first; col < last; ++col) {
      supernode_of[static_cast<size_t>(col)] = s;
      rows_.push_back(col);
    }
    rows_.insert(rows_.end(), pattern_begin(last - 1), pattern_end(last - 1));
    row_starts_.push_back(static_cast<int>(rows_.size()));
    const int width = last - first, height = row_starts_[static_cast<size_t>(s + 1)] - row_starts_[static_cast<size_t>(s)];
    block_starts_.push_back(block_starts_.back() + width * height);
    widest = std::max(widest, width);
    tallest = std::max(tallest, height);
    tallest_below = std::max(tallest_below, height - width);
  }
  blocks_.assign(static_cast<size_t>(block_starts_.back()), 0.0);
  diagonal_.assign(size, 0.0);
  // Where row r sits in supernode s's block rows.
  auto position_in = [&](int s, int row) {
    const int first = first_column_[static_cast<size_t>(s)];
    if (row < first_column_[static_cast<size_t>(s + 1)]) return row - first;
    const auto begin = rows_.begin() + row_starts_[static_cast<size_t>(s)];
    return static_cast<int>(std::lower_bound(begin, rows_.begin() + row_starts_[static_cast<size_t>(s + 1)], row) - begin);
  };

  // Each input value's slot: entry (i, j), i >= j permuted, is row i of
  // column j in j's supernode.
  value_targets_.clear();
  value_targets_.reserve(static_cast<size_t>(upper.nonZeros()));
  for (int col = 0; col < size_; ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(upper, col); it; ++it) {
      const int a = position[static_cast<size_t>(it.row())], b = position[static_cast<size_t>(col)];
      const int i = std::max(a, b), j = std::min(a, b), s = supernode_of[static_cast<size_t>(j)];
      const int height = row_starts_[static_cast<size_t>(s + 1)] - row_starts_[static_cast<size_t>(s)];
      value_targets_.push_back(block_starts_[static_cast<size_t>(s)] +
                               (j - first_column_[static_cast<size_t>(s)]) * height + position_in(s, i));
    }
  }

  // The updates: supernode s's rows below its columns, in runs that fall
  // in one later supernode's columns, and where all its rows from that run
  // on sit in that supernode's block (they are in its pattern: L's
  // pattern is closed under the elimination).
  update_starts_.assign(1, 0);
  updates_.clear();
  target_positions_.clear();
  for (int s = 0; s < supernodes; ++s) {
    const int width = first_column_[static_cast<size_t>(s + 1)] - first_column_[static_cast<size_t>(s)];
    const int* below = rows_.data() + row_starts_[static_cast<size_t>(s)] + width;
    const int count = row_starts_[static_cast<size_t>(s + 1)] - row_starts_[static_cast<size_t>(s)] - width;
    for (int first = 0; first < count;) {
      const int target = supernode_of[static_cast<size_t>(below[first])];
      int columns = 1;
      while (first + columns < count && below[first + columns] < first_column_[static_cast<size_t>(target + 1)]) ++columns;
      const int start = static_cast<int>(target_positions_.size());
      bool contiguous = true;
      for (int i = first; i < count; ++i) {
        target_positions_.push_back(position_in(target, below[i]));
        contiguous = contiguous && target_positions_.back() == target_positions_[static_cast<size_t>(start)] + (i - first);
      }
      updates_.push_back({target, first, columns, start, contiguous});
      first += columns;
    }
    update_starts_.push_back(static_cast<int>(updates_.size()));
  }
  work_column_.resize(widest);
  work_scaled_.resize(std::max(tallest_below, kPanelWidth), widest);
  work_panel_.resize(tallest_below, widest);
  work_solve_.resize(size_);
  work_gather_.resize(tallest);
}

int QuasidefiniteLdl::Factor(const double* values) {
  std::fill(blocks_.begin(), blocks_.end(), 0.0);
  for (size_t k = 0; k < value_targets_.size(); ++k) blocks_[static_cast<size_t>(value_targets_[k])] += values[k];
  int regularized = 0;
  double* w = work_column_.data();
  const int supernodes = static_cast<int>(first_column_.size()) - 1;
  for (int s = 0; s < supernodes; ++s) {
    const int first = first_column_[static_cast<size_t>(s)];
    const int width = first_column_[static_cast<size_t>(s + 1)] - first;
    const int height = row_starts_[static_cast<size_t>(s + 1)] - row_starts_[static_cast<size_t>(s)];
    double* block = blocks_.data() + block_starts_[static_cast<size_t>(s)];
    // The supernode's own columns, in panels of kPanelWidth: a panel less
    // the earlier columns' L(:, t) D(t) L(panel, t) (one matrix product),
    // then column by column within the panel, each divided by its pivot.
    // Siblings have L(j, t) = 0, so their panels skip the products.
    Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>> dense(block, height, width, Eigen::OuterStride<>(height));
    for (int panel_first = 0; panel_first < width; panel_first += kPanelWidth) {
      const int panel_width = std::min(kPanelWidth, width - panel_first);
      int earliest = 0;  // the columns t the loops below still subtract
      if (panel_first > 0 && (height - panel_first) * panel_width * panel_first >= kSmallestProduct) {
        auto scaled = work_scaled_.topLeftCorner(panel_width, panel_first);
        scaled = dense.block(panel_first, 0, panel_width, panel_first) *
                 Eigen::Map<const Eigen::VectorXd>(diagonal_.data() + first, panel_first).asDiagonal();
        if (!scaled.isZero(0)) {
          dense.block(panel_first, panel_first, height - panel_first, panel_width).noalias() -=
              dense.block(panel_first, 0, height - panel_first, panel_first) * scaled.transpose();
        }
        earliest = panel_first;
      }
      for (int j = panel_first; j < panel_first + panel_width; ++j) {
        double* column = block + j * height;
        for (int t = earliest; t < j; ++t) {
          const double scale = block[t * height + j] * diagonal_[static_cast<size_t>(first + t)];
          if (scale == 0) continue;
          const double* earlier = block + t * height;
          for (int i = j; i < height; ++i) column[i] -= earlier[i] * scale;
        }
        double d = column[j];
        const int sign = signs_[static_cast<size_t>(first + j)];
        if (!(sign * d > kDynamicEpsilon)) {
          d = sign * kDynamicDelta;
          ++regularized;
        }
        diagonal_[static_cast<size_t>(first + j)] = d;
        const double inverse = 1 / d;
        for (int i = j + 1; i < height; ++i) column[i] *= inverse;
      }
    }
    const int below = height - width;
    if (below == 0) continue;
    // Its contribution L_below D L_below' to the later supernodes, a panel
    // per target, subtracted at the target's positions.
    const ColumnBlock lower(block + width, below, width, Eigen::OuterStride<>(height));
    for (int t = 0; t < width; ++t) w[t] = diagonal_[static_cast<size_t>(first + t)];
    // L_below D, for the matrix products (a narrow or short block takes the
    // loops instead).
    const bool products = width * below >= kSmallestProduct / 8;
    if (products) work_scaled_.topLeftCorner(below, width) = lower * work_column_.head(width).asDiagonal();
    const int* below_rows = rows_.data() + row_starts_[static_cast<size_t>(s)] + width;
    for (int u = update_starts_[static_cast<size_t>(s)]; u < update_starts_[static_cast<size_t>(s + 1)]; ++u) {
      const Update& update = updates_[static_cast<size_t>(u)];
      const int target_first = first_column_[static_cast<size_t>(update.target)];
      const int target_height =
          row_starts_[static_cast<size_t>(update.target + 1)] - row_starts_[static_cast<size_t>(update.target)];
      double* target = blocks_.data() + block_starts_[static_cast<size_t>(update.target)];
      const int* positions = target_positions_.data() + update.positions;
      const int panel_rows = below - update.first;
      if (products && panel_rows * update.columns * width >= kSmallestProduct) {
        // In chunks of kPanelWidth target columns, each from its own first
        // row down (the rows above it are the target's upper triangle).
        for (int chunk = 0; chunk < update.columns; chunk += kPanelWidth) {
          const int columns = std::min(kPanelWidth, update.columns - chunk), rows = panel_rows - chunk;
          auto panel = work_panel_.topLeftCorner(rows, columns);
          panel.noalias() = work_scaled_.block(update.first + chunk, 0, rows, width) *
                            lower.middleRows(update.first + chunk, columns).transpose();
          const int* chunk_positions = positions + chunk;
          for (int c = 0; c < columns; ++c) {
            double* destination = target + (below_rows[update.first + chunk + c] - target_first) * target_height;
            const double* source = panel.col(c).data();
            if (update.contiguous) {
              destination += chunk_positions[0];
              for (int i = c; i < rows; ++i) destination[i] -= source[i];
            } else {
              for (int i = c; i < rows; ++i) destination[chunk_positions[i]] -= source[i];
            }
          }
        }
        continue;
      }
      for (int c = 0; c < update.columns; ++c) {
        double* destination = target + (below_rows[update.first + c] - target_first) * target_height;
        for (int t = 0; t < width; ++t) {
          const double* column = block + t * height + width + update.first;
          const double scale = column[c] * w[t];
          if (scale == 0) continue;
          if (update.contiguous) {
            double* consecutive = destination + positions[0];
            for (int i = c; i < panel_rows; ++i) consecutive[i] -= column[i] * scale;
          } else {
            for (int i = c; i < panel_rows; ++i) destination[positions[i]] -= column[i] * scale;
          }
        }
      }
    }
  }
  return regularized;
}

void QuasidefiniteLdl::Solve(Eigen::VectorXd* rhs) const {
  double* x = work_solve_.data();
  for (int i = 0; i < size_; ++i) x[i] = (*rhs)[permutation_[static_cast<size_t>(i)]];
  double* gathered = work_gather_.data();
  const int supernodes = static_cast<int>(first_column_.size()) - 1;
  // L y = b, a supernode at a time: its own unit lower triangle (none for
  // siblings), then its rows below (a dense product, then scattered).
  for (int s = 0; s < supernodes; ++s) {
    const int first = first_column_[static_cast<size_t>(s)];
    const int width = first_column_[static_cast<size_t>(s + 1)] - first;
    const int height = row_starts_[static_cast<size_t>(s + 1)] - row_starts_[static_cast<size_t>(s)];
    const double* block = blocks_.data() + block_starts_[static_cast<size_t>(s)];
    const int below = height - width;
    if (!independent_[static_cast<size_t>(s)]) {
      for (int j = 0; j < width; ++j) {
        const double xj = x[first + j];
        const double* column = block + j * height;
        for (int i = j + 1; i < width; ++i) x[first + i] -= column[i] * xj;
      }
    }
    if (below == 0) continue;
    const int* below_rows = rows_.data() + row_starts_[static_cast<size_t>(s)] + width;
    if (width * below >= kSmallestDenseSolve) {
      const ColumnBlock lower(block + width, below, width, Eigen::OuterStride<>(height));
      work_gather_.head(below).noalias() = lower * Eigen::Map<const Eigen::VectorXd>(x + first, width);
      for (int i = 0; i < below; ++i) x[below_rows[i]] -= gathered[i];
      continue;
    }
    for (int j = 0; j < width; ++j) {
      const double xj = x[first + j];
      const double* column = block + j * height + width;
      for (int i = 0; i < below; ++i) x[below_rows[i]] -= column[i] * xj;
    }
  }
  for (int j = 0; j < size_; ++j) x[j] /= diagonal_[static_cast<size_t>(j)];
  // L' x = y, backwards: the rows below gathered once (a dense product),
  // then the triangle.
  for (int s = supernodes - 1; s >= 0; --s) {
    const int first = first_column_[static_cast<size_t>(s)];
    const int width = first_column_[static_cast<size_t>(s + 1)] - first;
    const int height = row_starts_[static_cast<size_t>(s + 1)] - row_starts_[static_cast<size_t>(s)];
    const double* block = blocks_.data() + block_starts_[static_cast<size_t>(s)];
    const int below = height - width;
    if (below > 0) {
      const int* below_rows = rows_.data() + row_starts_[static_cast<size_t>(s)] + width;
      for (int i = 0; i < below; ++i) gathered[i] = x[below_rows[i]];
      if (width * below >= kSmallestDenseSolve) {
        const ColumnBlock lower(block + width, below, width, Eigen::OuterStride<>(height));
        Eigen::Map<Eigen::VectorXd>(x + first, width).noalias() -= lower.transpose() * work_gather_.head(below);
      } else {
        for (int j = 0; j < width; ++j) {
          const double* column = block + j * height + width;
          double sum = 0;
          for (int i = 0; i < below; ++i) sum += column[i] * gathered[i];
          x[first + j] -= sum;
        }
      }
    }
    if (independent_[static_cast<size_t>(s)]) continue;
    for (int j = width - 1; j >= 0; --j) {
      const double* column = block + j * height;
      double xj = x[first + j];
      for (int i = j + 1; i < width; ++i) xj -= column[i] * x[first + i];
      x[first + j] = xj;
    }
  }
  for (int i = 0; i < size_; ++i) (*rhs)[permutation_[static_cast<size_t>(i)]] = x[i];
}

}  // namespace drc
