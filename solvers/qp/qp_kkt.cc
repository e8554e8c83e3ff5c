#include <algorithm>

#include "solvers/qp/qp_kkt_internal.h"

namespace drc {

using qp_internal::ConeShape;
using qp_internal::NesterovToddScaling;

ConicQpKkt::ConicQpKkt(const ConicQp& problem, const ConeShape& shape, double regularization)
    : shape_(shape),
      n_(problem.num_variables()),
      p_(static_cast<int>(problem.A.rows())),
      m_(static_cast<int>(problem.G.rows())),
      regularization_(regularization) {
  const int size = n_ + p_ + m_;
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
      entries.emplace_back(col, n_ + p_ + static_cast<int>(it.row()), 1.0);
    }
  }
  for (int i = 0; i < n_ + p_ + shape.num_linear; ++i) entries.emplace_back(i, i, 1.0);
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = n_ + p_ + shape.cone_starts[c];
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
      g_positions_.push_back(Position(col, n_ + p_ + static_cast<int>(it.row())));
    }
  }
  for (int i = 0; i < n_; ++i) variable_diagonal_.push_back(Position(i, i));
  for (int i = n_; i < n_ + p_; ++i) equality_diagonal_.push_back(Position(i, i));
  for (int r = 0; r < shape.num_linear; ++r) {
    cone_entries_.push_back({Position(n_ + p_ + r, n_ + p_ + r), r, 0, 0, -1});
  }
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = n_ + p_ + shape.cone_starts[c];
    for (int j = 0; j < shape.cone_sizes[c]; ++j) {
      for (int i = 0; i <= j; ++i) {
        cone_entries_.push_back({Position(start + i, start + j), shape.cone_starts[c], i, j, static_cast<int>(c)});
      }
    }
  }
  std::vector<int> signs(static_cast<size_t>(size), -1);
  std::fill(signs.begin(), signs.begin() + n_, 1);
  factor_.Analyse(matrix_, std::move(signs));
  LoadMatrices(problem);
}

int ConicQpKkt::Position(int row, int col) const {
  const int* begin = matrix_.innerIndexPtr() + matrix_.outerIndexPtr()[col];
  const int* end = matrix_.innerIndexPtr() + matrix_.outerIndexPtr()[col + 1];
  return static_cast<int>(std::lower_bound(begin, end, row) - matrix_.innerIndexPtr());
}

void ConicQpKkt::LoadMatrices(const ConicQp& problem) {
  double* values = matrix_.valuePtr();
  std::fill(values, values + matrix_.nonZeros(), 0.0);
  const double* p = problem.P.valuePtr();
  for (size_t k = 0; k < p_positions_.size(); ++k) {
    if (p_positions_[k] >= 0) values[p_positions_[k]] += p[k];
  }
  const double* a = problem.A.valuePtr();
  for (size_t k = 0; k < a_positions_.size(); ++k) values[a_positions_[k]] = a[k];
  const double* g = problem.G.valuePtr();
  for (size_t k = 0; k < g_positions_.size(); ++k) values[g_positions_[k]] = g[k];
  for (int position : variable_diagonal_) values[position] += regularization_;
  for (int position : equality_diagonal_) values[position] = -regularization_;
}

bool ConicQpKkt::Factor(const NesterovToddScaling* scaling) {
  double* values = matrix_.valuePtr();
  for (const ConeEntry& entry : cone_entries_) {
    double value;
    if (scaling == nullptr) {
      value = entry.i == entry.j ? 1.0 : 0.0;
    } else {
      value = scaling->WSquaredEntry(entry.block_start, entry.i, entry.j, entry.cone);
    }
    values[entry.position] = -(value + (entry.i == entry.j ? regularization_ : 0.0));
  }
  if (!Eigen::Map<const Eigen::VectorXd>(values, matrix_.nonZeros()).allFinite()) return false;
  factor_.Factor(values);
  return true;
}

void ConicQpKkt::Multiply(const ConicQp& problem, const NesterovToddScaling* scaling, const Eigen::VectorXd& v,
                          Eigen::VectorXd* out) const {
  const auto x = v.head(n_);
  const auto y = v.segment(n_, p_);
  const Eigen::VectorXd z = v.tail(m_);
  out->resize(v.size());
  out->head(n_) = problem.P.selfadjointView<Eigen::Upper>() * x;
  out->head(n_) += problem.A.transpose() * y + problem.G.transpose() * z;
  out->segment(n_, p_) = problem.A * x;
  Eigen::VectorXd scaled;
  if (scaling == nullptr) {
    scaled = z;
  } else {
    scaling->ApplyWSquared(z, &scaled);
  }
  out->tail(m_) = problem.G * x - scaled;
}

void ConicQpKkt::Solve(const ConicQp& problem, const NesterovToddScaling* scaling, const Eigen::VectorXd& rhs,
                       int refinement_steps, Eigen::VectorXd* solution) {
  *solution = rhs;
  factor_.Solve(solution);
  Eigen::VectorXd product, correction;
  for (int step = 0; step < refinement_steps; ++step) {
    Multiply(problem, scaling, *solution, &product);
    correction = rhs - product;
    // The regularization's error is of its own size relative to the
    // solution; one round usually brings it to rounding.
    if (correction.lpNorm<Eigen::Infinity>() <= 1e-13 * (1 + rhs.lpNorm<Eigen::Infinity>())) break;
    factor_.Solve(&correction);
    *solution += correction;
  }
}

}  // namespace drc
