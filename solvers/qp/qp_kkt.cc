#include <algorithm>

#include "solvers/qp/qp_kkt_internal.h"

namespace drc {

using qp_internal::ConeShape;
using qp_internal::NesterovToddScaling;

void ComputeProducts(const ConicQp& problem, const Eigen::Ref<const Eigen::VectorXd>& x,
                     const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::Ref<const Eigen::VectorXd>& z,
                     ConicQpProducts* out) {
  const int n = problem.num_variables();
  out->px.setZero(n);
  out->dual_terms.setZero(n);
  out->ax.setZero(problem.A.rows());
  out->gx.setZero(problem.G.rows());
  for (int col = 0; col < n; ++col) {
    for (int k = problem.P.outerIndexPtr()[col]; k < problem.P.outerIndexPtr()[col + 1]; ++k) {
      const int row = problem.P.innerIndexPtr()[k];
      if (row > col) continue;
      const double value = problem.P.valuePtr()[k];
      out->px[row] += value * x[col];
      if (row != col) out->px[col] += value * x[row];
    }
    double dual = 0;
    for (int k = problem.A.outerIndexPtr()[col]; k < problem.A.outerIndexPtr()[col + 1]; ++k) {
      const int row = problem.A.innerIndexPtr()[k];
      const double value = problem.A.valuePtr()[k];
      dual += value * y[row];
      out->ax[row] += value * x[col];
    }
    for (int k = problem.G.outerIndexPtr()[col]; k < problem.G.outerIndexPtr()[col + 1]; ++k) {
      const int row = problem.G.innerIndexPtr()[k];
      const double value = problem.G.valuePtr()[k];
      dual += value * z[row];
      out->gx[row] += value * x[col];
    }
    out->dual_terms[col] = dual;
  }
}

namespace {

// Linear rows with at most this many entries are eliminated into the
// reduced matrix (a scenario row of one stage has the stage's n entries).
constexpr int kLargestEliminatedRow = 8;

}  // namespace

ConicQpKkt::ConicQpKkt(const ConicQp& problem, const ConeShape& shape, double regularization)
    : n_(problem.num_variables()),
      p_(static_cast<int>(problem.A.rows())),
      m_(static_cast<int>(problem.G.rows())),
      linear_(shape.num_linear),
      regularization_(regularization) {
  // Which G rows stay in the reduced matrix.
  Eigen::VectorXi row_widths = Eigen::VectorXi::Zero(m_);
  for (int col = 0; col < problem.G.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.G, col); it; ++it) ++row_widths[it.row()];
  }
  reduced_index_.assign(static_cast<size_t>(m_), -1);
  for (int r = 0; r < m_; ++r) {
    if (r < linear_ && row_widths[r] <= kLargestEliminatedRow) {
      eliminated_rows_.push_back(r);
    } else {
      reduced_index_[static_cast<size_t>(r)] = n_ + p_ + kept_++;
      kept_rows_.push_back(r);
      if (r < linear_) kept_linear_rows_.push_back(r);
    }
  }
  const int size = n_ + p_ + kept_;
  {
    // linear_rows_ = the eliminated rows of G, by row.
    std::vector<Eigen::Triplet<double>> rows;
    std::vector<int> order(static_cast<size_t>(m_), -1);
    for (size_t i = 0; i < eliminated_rows_.size(); ++i) order[static_cast<size_t>(eliminated_rows_[i])] = static_cast<int>(i);
    for (int col = 0; col < problem.G.outerSize(); ++col) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(problem.G, col); it; ++it) {
        if (order[static_cast<size_t>(it.row())] >= 0) rows.emplace_back(order[static_cast<size_t>(it.row())], col, 1.0);
      }
    }
    linear_rows_.resize(static_cast<Eigen::Index>(eliminated_rows_.size()), n_);
    linear_rows_.setFromTriplets(rows.begin(), rows.end());
    linear_rows_.makeCompressed();
  }
  const int eliminated = static_cast<int>(eliminated_rows_.size());
  std::vector<Eigen::Triplet<double>> entries;
  for (int col = 0; col < problem.P.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.P, col); it; ++it) {
      if (it.row() <= col) entries.emplace_back(static_cast<int>(it.row()), col, 1.0);
    }
  }
  for (int col = 0; col < problem.A.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.A, col); it; ++it) {
      entries.emplace_back(col, n_ + static_cast<int>(it.row()), 1.0);
    }
  }
  for (int col = 0; col < problem.G.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.G, col); it; ++it) {
      const int index = reduced_index_[static_cast<size_t>(it.row())];
      if (index >= 0) entries.emplace_back(col, index, 1.0);
    }
  }
  for (int r = 0; r < eliminated; ++r) {
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator a(linear_rows_, r); a; ++a) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator b = a; b; ++b) {
        entries.emplace_back(static_cast<int>(a.col()), static_cast<int>(b.col()), 1.0);
      }
    }
  }
  for (int i = 0; i < n_ + p_; ++i) entries.emplace_back(i, i, 1.0);
  for (int r : kept_linear_rows_) {
    const int index = reduced_index_[static_cast<size_t>(r)];
    entries.emplace_back(index, index, 1.0);
  }
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = reduced_index_[static_cast<size_t>(shape.cone_starts[c])];
    for (int j = 0; j < shape.cone_sizes[c]; ++j) {
      for (int i = 0; i <= j; ++i) entries.emplace_back(start + i, start + j, 1.0);
    }
  }
  matrix_.resize(size, size);
  matrix_.setFromTriplets(entries.begin(), entries.end());
  matrix_.makeCompressed();

  for (int col = 0; col < problem.P.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.P, col); it; ++it) {
      p_positions_.push_back(it.row() <= col ? Position(static_cast<int>(it.row()), col) : -1);
    }
  }
  for (int col = 0; col < problem.A.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.A, col); it; ++it) {
      a_positions_.push_back(Position(col, n_ + static_cast<int>(it.row())));
    }
  }
  for (int col = 0; col < problem.G.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.G, col); it; ++it) {
      const int index = reduced_index_[static_cast<size_t>(it.row())];
      g_kept_positions_.push_back(index >= 0 ? Position(col, index) : -1);
    }
  }
  for (int r : kept_linear_rows_) {
    const int index = reduced_index_[static_cast<size_t>(r)];
    kept_linear_diagonal_.push_back(Position(index, index));
  }
  for (int r = 0; r < eliminated; ++r) {
    row_pair_starts_.push_back(static_cast<int>(row_pair_positions_.size()));
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator a(linear_rows_, r); a; ++a) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator b = a; b; ++b) {
        row_pair_positions_.push_back(Position(static_cast<int>(a.col()), static_cast<int>(b.col())));
      }
    }
  }
  row_pair_starts_.push_back(static_cast<int>(row_pair_positions_.size()));
  for (int i = 0; i < n_; ++i) variable_diagonal_.push_back(Position(i, i));
  for (int i = n_; i < n_ + p_; ++i) equality_diagonal_.push_back(Position(i, i));
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = reduced_index_[static_cast<size_t>(shape.cone_starts[c])];
    for (int j = 0; j < shape.cone_sizes[c]; ++j) {
      for (int i = 0; i <= j; ++i) cone_entries_.push_back({Position(start + i, start + j), i, j, static_cast<int>(c)});
    }
  }
  std::vector<int> signs(static_cast<size_t>(size), -1);
  std::fill(signs.begin(), signs.begin() + n_, 1);
  factor_.Analyse(matrix_, std::move(signs));
  inverse_weights_ = Eigen::VectorXd::Ones(eliminated);
  LoadMatrices(problem);
}

int ConicQpKkt::Position(int row, int col) const {
  const int* begin = matrix_.innerIndexPtr() + matrix_.outerIndexPtr()[col];
  const int* end = matrix_.innerIndexPtr() + matrix_.outerIndexPtr()[col + 1];
  return static_cast<int>(std::lower_bound(begin, end, row) - matrix_.innerIndexPtr());
}

void ConicQpKkt::LoadMatrices(const ConicQp& problem) {
  base_values_.assign(static_cast<size_t>(matrix_.nonZeros()), 0.0);
  const double* p = problem.P.valuePtr();
  for (size_t k = 0; k < p_positions_.size(); ++k) {
    if (p_positions_[k] >= 0) base_values_[static_cast<size_t>(p_positions_[k])] += p[k];
  }
  const double* a = problem.A.valuePtr();
  for (size_t k = 0; k < a_positions_.size(); ++k) base_values_[static_cast<size_t>(a_positions_[k])] = a[k];
  const double* g = problem.G.valuePtr();
  for (size_t k = 0; k < g_kept_positions_.size(); ++k) {
    if (g_kept_positions_[k] >= 0) base_values_[static_cast<size_t>(g_kept_positions_[k])] = g[k];
  }
  for (int position : variable_diagonal_) base_values_[static_cast<size_t>(position)] += regularization_;
  for (int position : equality_diagonal_) base_values_[static_cast<size_t>(position)] = -regularization_;
  // The eliminated rows' values, in linear_rows_'s (row-major) order.
  std::vector<int> next(static_cast<size_t>(linear_rows_.rows()));
  for (Eigen::Index i = 0; i < linear_rows_.rows(); ++i) next[static_cast<size_t>(i)] = linear_rows_.outerIndexPtr()[i];
  std::vector<int> order(static_cast<size_t>(m_), -1);
  for (size_t i = 0; i < eliminated_rows_.size(); ++i) order[static_cast<size_t>(eliminated_rows_[i])] = static_cast<int>(i);
  for (int col = 0; col < problem.G.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.G, col); it; ++it) {
      const int row = order[static_cast<size_t>(it.row())];
      if (row >= 0) linear_rows_.valuePtr()[next[static_cast<size_t>(row)]++] = it.value();
    }
  }
}

bool ConicQpKkt::Factor(const NesterovToddScaling* scaling) {
  double* values = matrix_.valuePtr();
  std::copy(base_values_.begin(), base_values_.end(), values);
  const int eliminated = static_cast<int>(eliminated_rows_.size());
  for (int r = 0; r < eliminated; ++r) {
    const double w = scaling == nullptr ? 1.0 : scaling->linear_w[eliminated_rows_[static_cast<size_t>(r)]];
    inverse_weights_[r] = 1 / (w * w);
  }
  for (size_t k = 0; k < kept_linear_rows_.size(); ++k) {
    const double w = scaling == nullptr ? 1.0 : scaling->linear_w[kept_linear_rows_[k]];
    values[kept_linear_diagonal_[k]] = -(w * w + regularization_);
  }
  const int* row_starts = linear_rows_.outerIndexPtr();
  const double* row_values = linear_rows_.valuePtr();
  for (int r = 0; r < eliminated; ++r) {
    const double weight = inverse_weights_[r];
    const int first = row_starts[r], last = row_starts[r + 1];
    const int* position = row_pair_positions_.data() + row_pair_starts_[static_cast<size_t>(r)];
    for (int a = first; a < last; ++a) {
      const double scaled = weight * row_values[a];
      for (int b = a; b < last; ++b) values[*position++] += scaled * row_values[b];
    }
  }
  for (const ConeEntry& entry : cone_entries_) {
    double value;
    if (scaling == nullptr) {
      value = entry.i == entry.j ? 1.0 : 0.0;
    } else {
      value = scaling->WSquaredEntry(0, entry.i, entry.j, entry.cone);
    }
    values[entry.position] = -(value + (entry.i == entry.j ? regularization_ : 0.0));
  }
  if (!Eigen::Map<const Eigen::VectorXd>(values, matrix_.nonZeros()).allFinite()) return false;
  regularized_pivots_ = factor_.Factor(values);
  return true;
}

void ConicQpKkt::SolveOnce(const Eigen::VectorXd& rhs, Eigen::VectorXd* solution) {
  // Reduced right-hand side: r_x + G_l' W_l^-2 r_z,l, then r_y and the
  // kept rows' r_z. Written as loops over the rows: Eigen's sparse products
  // allocate a temporary per call, which at these sizes costs more than
  // the arithmetic.
  const int eliminated = static_cast<int>(eliminated_rows_.size());
  const int* starts = linear_rows_.outerIndexPtr();
  const int* columns = linear_rows_.innerIndexPtr();
  const double* values = linear_rows_.valuePtr();
  const double* r_z = rhs.data() + n_ + p_;
  work_rhs_.resize(n_ + p_ + kept_);
  double* reduced = work_rhs_.data();
  std::copy(rhs.data(), rhs.data() + n_ + p_, reduced);
  for (int i = 0; i < eliminated; ++i) {
    const double scaled = inverse_weights_[i] * r_z[eliminated_rows_[static_cast<size_t>(i)]];
    for (int k = starts[i]; k < starts[i + 1]; ++k) reduced[columns[k]] += values[k] * scaled;
  }
  for (int r : kept_rows_) reduced[reduced_index_[static_cast<size_t>(r)]] = r_z[r];
  factor_.Solve(&work_rhs_);
  solution->resize(rhs.size());
  double* out = solution->data();
  std::copy(reduced, reduced + n_ + p_, out);
  double* dz = out + n_ + p_;
  for (int i = 0; i < eliminated; ++i) {
    const int row = eliminated_rows_[static_cast<size_t>(i)];
    double product = 0;
    for (int k = starts[i]; k < starts[i + 1]; ++k) product += values[k] * reduced[columns[k]];
    dz[row] = inverse_weights_[i] * (product - r_z[row]);
  }
  for (int r : kept_rows_) dz[r] = reduced[reduced_index_[static_cast<size_t>(r)]];
}

void ConicQpKkt::Multiply(const ConicQp& problem, const NesterovToddScaling* scaling, const Eigen::VectorXd& v,
                          Eigen::VectorXd* out) const {
  const Eigen::Map<const Eigen::VectorXd> x(v.data(), n_), y(v.data() + n_, p_), z(v.data() + n_ + p_, m_);
  ComputeProducts(problem, x, y, z, &products_);
  out->resize(v.size());
  out->head(n_) = products_.px + products_.dual_terms;
  out->segment(n_, p_) = products_.ax;
  if (scaling == nullptr) {
    out->tail(m_) = products_.gx - z;
    return;
  }
  scaled_input_ = z;
  scaling->ApplyWSquared(scaled_input_, &scaled_);
  out->tail(m_) = products_.gx - scaled_;
}

void ConicQpKkt::Solve(const ConicQp& problem, const NesterovToddScaling* scaling, const Eigen::VectorXd& rhs,
                       int refinement_steps, Eigen::VectorXd* solution) {
  SolveOnce(rhs, solution);
  for (int step = 0; step < refinement_steps; ++step) {
    Multiply(problem, scaling, *solution, &refinement_product_);
    correction_ = rhs - refinement_product_;
    // The regularization's error is of its own size relative to the
    // solution; one round usually brings it to rounding, more are spent only
    // on an ill-conditioned system (late iterations, weights 1e-12..1e12).
    if (correction_.lpNorm<Eigen::Infinity>() <= 1e-12 * (1 + rhs.lpNorm<Eigen::Infinity>())) break;
    SolveOnce(correction_, &refinement_);
    *solution += refinement_;
  }
}

}  // namespace drc
