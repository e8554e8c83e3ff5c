#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Eigenvalues>

#include "solvers/sqp/sqp_subproblem_internal.h"

namespace drc::sqp_internal {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Hessian blocks up to this size are convexified exactly (eigenvalues
// clipped at zero); larger ones get a diagonal shift (Gershgorin's bound).
constexpr int kLargestDenseBlock = 100;
// Ipopt's s_max: multipliers above this average size scale the
// stationarity and complementarity measures down.
constexpr double kMultiplierScale = 100;
// Multipliers below this fraction of the largest are left out of the
// Hessian (their curvature is below the KKT tolerance's reach).
constexpr double kNegligibleMultiplier = 1e-10;

using Triplets = std::vector<Eigen::Triplet<double>>;

int PositionOf(const Eigen::SparseMatrix<double>& matrix, int row, int col) {
  const int* begin = matrix.innerIndexPtr() + matrix.outerIndexPtr()[col];
  const int* end = matrix.innerIndexPtr() + matrix.outerIndexPtr()[col + 1];
  return static_cast<int>(std::lower_bound(begin, end, row) - matrix.innerIndexPtr());
}

Eigen::SparseMatrix<double> FromTriplets(int rows, int cols, const Triplets& triplets) {
  Eigen::SparseMatrix<double> matrix(rows, cols);
  matrix.setFromTriplets(triplets.begin(), triplets.end());
  matrix.makeCompressed();
  return matrix;
}

int Find(std::vector<int>* parent, int i) {
  while ((*parent)[static_cast<size_t>(i)] != i) {
    (*parent)[static_cast<size_t>(i)] = (*parent)[static_cast<size_t>((*parent)[static_cast<size_t>(i)])];
    i = (*parent)[static_cast<size_t>(i)];
  }
  return i;
}

}  // namespace

SqpSubproblem::SqpSubproblem(const NonlinearProgram& program)
    : n_(program.num_variables()),
      m_(program.num_constraints()),
      jacobian_structure_(program.JacobianStructure()),
      hessian_structure_(program.HessianStructure()),
      cones_(program.SecondOrderConeRows()) {
  ReadBounds(program);
  const size_t n = static_cast<size_t>(n_), m = static_cast<size_t>(m_);
  cone_of_row_.assign(m, -1);
  for (size_t c = 0; c < cones_.size(); ++c) cone_of_row_[static_cast<size_t>(cones_[c].row)] = static_cast<int>(c);

  // Rows of A and of G's linear part.
  equality_row_.assign(m, -1);
  upper_row_.assign(m, -1);
  lower_row_.assign(m, -1);
  bound_upper_row_.assign(n, -1);
  bound_lower_row_.assign(n, -1);
  int equalities = 0, linear = 0;
  for (size_t r = 0; r < m; ++r) {
    if (cone_of_row_[r] >= 0) continue;
    if (g_lower_[static_cast<Eigen::Index>(r)] == g_upper_[static_cast<Eigen::Index>(r)]) {
      equality_row_[r] = equalities++;
      continue;
    }
    // Both sides get a row while finite at setup; a side that becomes
    // infinite later keeps its row with a large right-hand side.
    if (std::isfinite(g_upper_[static_cast<Eigen::Index>(r)])) upper_row_[r] = linear++;
    if (std::isfinite(g_lower_[static_cast<Eigen::Index>(r)])) lower_row_[r] = linear++;
  }
  for (size_t i = 0; i < n; ++i) {
    if (std::isfinite(w_upper_[static_cast<Eigen::Index>(i)])) bound_upper_row_[i] = linear++;
    if (std::isfinite(w_lower_[static_cast<Eigen::Index>(i)])) bound_lower_row_[i] = linear++;
  }
  int rows = linear;
  for (const SecondOrderConeRow& cone : cones_) {
    cone_first_row_.push_back(rows);
    qp_.cone_sizes.push_back(1 + static_cast<int>(cone.vector_variables.size()));
    rows += qp_.cone_sizes.back();
  }
  qp_.num_linear = linear;

  Triplets a_entries, g_entries;
  for (const SparseEntry& entry : jacobian_structure_) {
    const size_t r = static_cast<size_t>(entry.row);
    if (equality_row_[r] >= 0) a_entries.emplace_back(equality_row_[r], entry.col, 1.0);
    if (upper_row_[r] >= 0) g_entries.emplace_back(upper_row_[r], entry.col, 1.0);
    if (lower_row_[r] >= 0) g_entries.emplace_back(lower_row_[r], entry.col, 1.0);
  }
  for (size_t i = 0; i < n; ++i) {
    if (bound_upper_row_[i] >= 0) g_entries.emplace_back(bound_upper_row_[i], static_cast<int>(i), 1.0);
    if (bound_lower_row_[i] >= 0) g_entries.emplace_back(bound_lower_row_[i], static_cast<int>(i), -1.0);
  }
  for (size_t c = 0; c < cones_.size(); ++c) {
    g_entries.emplace_back(cone_first_row_[c], cones_[c].bound_variable, -1.0);
    for (size_t j = 0; j < cones_[c].vector_variables.size(); ++j) {
      g_entries.emplace_back(cone_first_row_[c] + 1 + static_cast<int>(j), cones_[c].vector_variables[j], -1.0);
    }
  }
  qp_.A = FromTriplets(equalities, n_, a_entries);
  qp_.G = FromTriplets(rows, n_, g_entries);
  qp_.b = Eigen::VectorXd::Zero(equalities);
  qp_.h = Eigen::VectorXd::Zero(rows);
  qp_.q = Eigen::VectorXd::Zero(n_);
  // Bound and cone entries are constants (+-1), set here once; only the
  // Jacobian's positions are rewritten per iteration.
  for (const SparseEntry& entry : jacobian_structure_) {
    const size_t r = static_cast<size_t>(entry.row);
    jacobian_in_a_.push_back(equality_row_[r] >= 0 ? PositionOf(qp_.A, equality_row_[r], entry.col) : -1);
    jacobian_in_g_upper_.push_back(upper_row_[r] >= 0 ? PositionOf(qp_.G, upper_row_[r], entry.col) : -1);
    jacobian_in_g_lower_.push_back(lower_row_[r] >= 0 ? PositionOf(qp_.G, lower_row_[r], entry.col) : -1);
  }

  // The Hessian's pattern (upper), made dense within each small connected
  // component so that an eigenvalue clip keeps to the pattern.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const SparseEntry& entry : hessian_structure_) {
    parent[static_cast<size_t>(Find(&parent, entry.row))] = Find(&parent, entry.col);
  }
  std::vector<std::vector<int>> members(n);
  for (size_t i = 0; i < n; ++i) members[static_cast<size_t>(Find(&parent, static_cast<int>(i)))].push_back(static_cast<int>(i));
  Triplets p_entries;
  for (size_t i = 0; i < n; ++i) p_entries.emplace_back(static_cast<int>(i), static_cast<int>(i), 1.0);
  for (const SparseEntry& entry : hessian_structure_) {
    p_entries.emplace_back(std::min(entry.row, entry.col), std::max(entry.row, entry.col), 1.0);
  }
  for (std::vector<int>& component : members) {
    if (component.size() < 2) continue;
    if (static_cast<int>(component.size()) <= kLargestDenseBlock) {
      for (size_t a = 0; a < component.size(); ++a) {
        for (size_t b = a; b < component.size(); ++b) p_entries.emplace_back(component[a], component[b], 1.0);
      }
    }
    components_.push_back(std::move(component));
  }
  qp_.P = FromTriplets(n_, n_, p_entries);
  for (const SparseEntry& entry : hessian_structure_) {
    hessian_in_p_.push_back(PositionOf(qp_.P, std::min(entry.row, entry.col), std::max(entry.row, entry.col)));
  }
  for (int i = 0; i < n_; ++i) diagonal_in_p_.push_back(PositionOf(qp_.P, i, i));
  for (const std::vector<int>& component : components_) {
    std::vector<int> positions;
    if (static_cast<int>(component.size()) <= kLargestDenseBlock) {
      for (size_t a = 0; a < component.size(); ++a) {
        for (size_t b = a; b < component.size(); ++b) positions.push_back(PositionOf(qp_.P, component[a], component[b]));
      }
    }
    component_positions_.push_back(std::move(positions));
  }
  hessian_values_.resize(static_cast<Eigen::Index>(hessian_structure_.size()));
}

bool SqpSubproblem::Matches(const NonlinearProgram& program) const {
  if (program.num_variables() != n_ || program.num_constraints() != m_) return false;
  const std::vector<SparseEntry> jacobian = program.JacobianStructure();
  const std::vector<SparseEntry> hessian = program.HessianStructure();
  const std::vector<SecondOrderConeRow> cones = program.SecondOrderConeRows();
  auto same_entries = [](const std::vector<SparseEntry>& a, const std::vector<SparseEntry>& b) {
    return a.size() == b.size() &&
           std::equal(a.begin(), a.end(), b.begin(), [](const SparseEntry& x, const SparseEntry& y) {
             return x.row == y.row && x.col == y.col;
           });
  };
  if (!same_entries(jacobian, jacobian_structure_) || !same_entries(hessian, hessian_structure_)) return false;
  if (cones.size() != cones_.size()) return false;
  for (size_t c = 0; c < cones.size(); ++c) {
    if (cones[c].row != cones_[c].row || cones[c].bound_variable != cones_[c].bound_variable ||
        cones[c].vector_variables != cones_[c].vector_variables) {
      return false;
    }
  }
  // Which sides are finite decides the layout.
  Eigen::VectorXd w_lower, w_upper, g_lower, g_upper;
  program.Bounds(&w_lower, &w_upper, &g_lower, &g_upper);
  for (int r = 0; r < m_; ++r) {
    if (cone_of_row_[static_cast<size_t>(r)] >= 0) continue;
    const bool equality = g_lower[r] == g_upper[r];
    if (equality != (equality_row_[static_cast<size_t>(r)] >= 0)) return false;
    if (equality) continue;
    if (std::isfinite(g_upper[r]) && upper_row_[static_cast<size_t>(r)] < 0) return false;
    if (std::isfinite(g_lower[r]) && lower_row_[static_cast<size_t>(r)] < 0) return false;
  }
  for (int i = 0; i < n_; ++i) {
    if (std::isfinite(w_upper[i]) && bound_upper_row_[static_cast<size_t>(i)] < 0) return false;
    if (std::isfinite(w_lower[i]) && bound_lower_row_[static_cast<size_t>(i)] < 0) return false;
  }
  return true;
}

void SqpSubproblem::ReadBounds(const NonlinearProgram& program) {
  program.Bounds(&w_lower_, &w_upper_, &g_lower_, &g_upper_);
}

void SqpSubproblem::Clip(Eigen::VectorXd* w) const { *w = w->cwiseMax(w_lower_).cwiseMin(w_upper_); }

bool SqpSubproblem::Evaluate(const NonlinearProgram& program, const Eigen::VectorXd& w, PointEvaluation* point) const {
  point->w = w;
  point->jacobian_values.resize(static_cast<Eigen::Index>(jacobian_structure_.size()));
  return program.Objective(w, &point->objective) && std::isfinite(point->objective) &&
         program.ObjectiveGradient(w, &point->gradient) && point->gradient.allFinite() &&
         program.ConstraintsAndJacobian(w, &point->constraints, point->jacobian_values.data()) &&
         point->constraints.allFinite() && point->jacobian_values.allFinite();
}

bool SqpSubproblem::FillHessian(const NonlinearProgram& program, const PointEvaluation& point,
                                const Multipliers& multipliers, double shift) {
  // Rows whose multiplier is negligible (inactive rows, where the
  // interior-point QP leaves z ~ mu / s) add nothing measurable to the
  // Hessian: skipping them saves their second derivatives, which dominate
  // the cost of gradient-norm and support-point rows.
  Eigen::VectorXd weights = multipliers.constraints;
  const double negligible = kNegligibleMultiplier * (1 + (weights.size() ? weights.lpNorm<Eigen::Infinity>() : 0.0));
  for (Eigen::Index r = 0; r < weights.size(); ++r) {
    if (std::abs(weights[r]) <= negligible) weights[r] = 0;
  }
  for (const SecondOrderConeRow& cone : cones_) weights[cone.row] = 0;
  if (!program.HessianValues(point.w, 1.0, weights, hessian_values_.data()) || !hessian_values_.allFinite()) {
    return false;
  }
  double* values = qp_.P.valuePtr();
  std::fill(values, values + qp_.P.nonZeros(), 0.0);
  for (size_t k = 0; k < hessian_in_p_.size(); ++k) {
    // Off-diagonal entries were given once for the lower triangle; the
    // upper holds the same value.
    values[hessian_in_p_[k]] += hessian_values_[static_cast<Eigen::Index>(k)];
  }
  // Convexify: clip each small block's negative eigenvalues to zero, shift
  // a large block by its Gershgorin bound.
  for (size_t c = 0; c < components_.size(); ++c) {
    const std::vector<int>& component = components_[c];
    const Eigen::Index size = static_cast<Eigen::Index>(component.size());
    if (component_positions_[c].empty()) {
      double lowest = kInfinity;
      for (int i : component) {
        double off = 0;
        for (int j : component) {
          if (j == i) continue;
          const int row = std::min(i, j), col = std::max(i, j);
          const int position = PositionOf(qp_.P, row, col);
          if (position < qp_.P.outerIndexPtr()[col + 1] && qp_.P.innerIndexPtr()[position] == row) {
            off += std::abs(values[position]);
          }
        }
        lowest = std::min(lowest, values[diagonal_in_p_[static_cast<size_t>(i)]] - off);
      }
      if (lowest < 0) {
        for (int i : component) values[diagonal_in_p_[static_cast<size_t>(i)]] -= lowest;
      }
      continue;
    }
    Eigen::MatrixXd block(size, size);
    size_t k = 0;
    for (Eigen::Index a = 0; a < size; ++a) {
      for (Eigen::Index b = a; b < size; ++b) block(a, b) = block(b, a) = values[component_positions_[c][k++]];
    }
    if (block.llt().info() == Eigen::Success) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(block);
    const Eigen::MatrixXd clipped =
        eigen.eigenvectors() * eigen.eigenvalues().cwiseMax(0.0).asDiagonal() * eigen.eigenvectors().transpose();
    k = 0;
    for (Eigen::Index a = 0; a < size; ++a) {
      for (Eigen::Index b = a; b < size; ++b) values[component_positions_[c][k++]] = clipped(a, b);
    }
  }
  for (int i = 0; i < n_; ++i) {
    double& diagonal = values[diagonal_in_p_[static_cast<size_t>(i)]];
    if (diagonal < 0) diagonal = 0;  // a singleton's negative curvature
    diagonal += shift;
  }
  return true;
}

void SqpSubproblem::FillConstraints(const PointEvaluation& point) {
  qp_.q = point.gradient;
  double* a = qp_.A.valuePtr();
  double* g = qp_.G.valuePtr();
  for (size_t k = 0; k < jacobian_structure_.size(); ++k) {
    const double value = point.jacobian_values[static_cast<Eigen::Index>(k)];
    if (jacobian_in_a_[k] >= 0) a[jacobian_in_a_[k]] = value;
    if (jacobian_in_g_upper_[k] >= 0) g[jacobian_in_g_upper_[k]] = value;
    if (jacobian_in_g_lower_[k] >= 0) g[jacobian_in_g_lower_[k]] = -value;
  }
  // A side made infinite after setup keeps its row, far from binding.
  auto finite_or_far = [](double value) { return std::isfinite(value) ? value : 1e20; };
  for (int r = 0; r < m_; ++r) {
    const size_t row = static_cast<size_t>(r);
    const double value = point.constraints[r];
    if (equality_row_[row] >= 0) qp_.b[equality_row_[row]] = g_upper_[r] - value;
    if (upper_row_[row] >= 0) qp_.h[upper_row_[row]] = finite_or_far(g_upper_[r] - value);
    if (lower_row_[row] >= 0) qp_.h[lower_row_[row]] = finite_or_far(value - g_lower_[r]);
  }
  for (int i = 0; i < n_; ++i) {
    const size_t index = static_cast<size_t>(i);
    if (bound_upper_row_[index] >= 0) qp_.h[bound_upper_row_[index]] = finite_or_far(w_upper_[i] - point.w[i]);
    if (bound_lower_row_[index] >= 0) qp_.h[bound_lower_row_[index]] = finite_or_far(point.w[i] - w_lower_[i]);
  }
  for (size_t c = 0; c < cones_.size(); ++c) {
    qp_.h[cone_first_row_[c]] = point.w[cones_[c].bound_variable];
    for (size_t j = 0; j < cones_[c].vector_variables.size(); ++j) {
      qp_.h[cone_first_row_[c] + 1 + static_cast<int>(j)] = point.w[cones_[c].vector_variables[j]];
    }
  }
}

Multipliers SqpSubproblem::MultipliersFrom(const ConicQpSolution& solution) const {
  Multipliers out;
  out.constraints = Eigen::VectorXd::Zero(m_);
  out.bound_lower = Eigen::VectorXd::Zero(n_);
  out.bound_upper = Eigen::VectorXd::Zero(n_);
  for (int r = 0; r < m_; ++r) {
    const size_t row = static_cast<size_t>(r);
    if (equality_row_[row] >= 0) out.constraints[r] = solution.y[equality_row_[row]];
    if (upper_row_[row] >= 0) out.constraints[r] += solution.z[upper_row_[row]];
    if (lower_row_[row] >= 0) out.constraints[r] -= solution.z[lower_row_[row]];
  }
  for (int i = 0; i < n_; ++i) {
    const size_t index = static_cast<size_t>(i);
    if (bound_upper_row_[index] >= 0) out.bound_upper[i] = solution.z[bound_upper_row_[index]];
    if (bound_lower_row_[index] >= 0) out.bound_lower[i] = solution.z[bound_lower_row_[index]];
  }
  for (size_t c = 0; c < cones_.size(); ++c) {
    out.cones.push_back(solution.z.segment(cone_first_row_[c], qp_.cone_sizes[c]));
    out.constraints[cones_[c].row] = out.cones.back()[0];
  }
  return out;
}

void SqpSubproblem::QpDualsFrom(const Multipliers& multipliers, Eigen::VectorXd* y, Eigen::VectorXd* z) const {
  y->setZero(qp_.b.size());
  z->setZero(qp_.h.size());
  for (int r = 0; r < m_; ++r) {
    const size_t row = static_cast<size_t>(r);
    const double lambda = multipliers.constraints[r];
    if (equality_row_[row] >= 0) (*y)[equality_row_[row]] = lambda;
    if (upper_row_[row] >= 0) (*z)[upper_row_[row]] = std::max(lambda, 0.0);
    if (lower_row_[row] >= 0) (*z)[lower_row_[row]] = std::max(-lambda, 0.0);
  }
  for (int i = 0; i < n_; ++i) {
    const size_t index = static_cast<size_t>(i);
    if (bound_upper_row_[index] >= 0) (*z)[bound_upper_row_[index]] = multipliers.bound_upper[i];
    if (bound_lower_row_[index] >= 0) (*z)[bound_lower_row_[index]] = multipliers.bound_lower[i];
  }
  for (size_t c = 0; c < cones_.size(); ++c) z->segment(cone_first_row_[c], qp_.cone_sizes[c]) = multipliers.cones[c];
}

Multipliers SqpSubproblem::InitialMultipliers(const NlpWarmStart* warm_start, const Eigen::VectorXd& w) const {
  Multipliers out;
  out.constraints = Eigen::VectorXd::Zero(m_);
  out.bound_lower = Eigen::VectorXd::Zero(n_);
  out.bound_upper = Eigen::VectorXd::Zero(n_);
  if (warm_start != nullptr) {
    out.constraints = warm_start->constraint_multipliers;
    out.bound_lower = warm_start->bound_lower_multipliers;
    out.bound_upper = warm_start->bound_upper_multipliers;
  }
  for (const SecondOrderConeRow& cone : cones_) {
    // The cone's dual that a row multiplier lambda stands for at w:
    // (lambda, -lambda beta / ||beta||).
    Eigen::VectorXd dual = Eigen::VectorXd::Zero(1 + static_cast<Eigen::Index>(cone.vector_variables.size()));
    const double lambda = std::max(0.0, out.constraints[cone.row]);
    dual[0] = lambda;
    Eigen::VectorXd beta(static_cast<Eigen::Index>(cone.vector_variables.size()));
    for (size_t j = 0; j < cone.vector_variables.size(); ++j) beta[static_cast<Eigen::Index>(j)] = w[cone.vector_variables[j]];
    if (beta.norm() > 0) dual.tail(beta.size()) = -lambda * beta / beta.norm();
    out.cones.push_back(dual);
  }
  return out;
}

double SqpSubproblem::Infeasibility(const PointEvaluation& point) const {
  double total = 0;
  for (int r = 0; r < m_; ++r) {
    if (cone_of_row_[static_cast<size_t>(r)] >= 0) continue;
    const double value = point.constraints[r];
    total += std::max({0.0, value - g_upper_[r], g_lower_[r] - value});
  }
  for (const SecondOrderConeRow& cone : cones_) {
    double squared = 0;
    for (int v : cone.vector_variables) squared += point.w[v] * point.w[v];
    total += std::max(0.0, std::sqrt(squared) - point.w[cone.bound_variable]);
  }
  return total;
}

KktMeasure SqpSubproblem::Measure(const PointEvaluation& point, const Multipliers& multipliers) const {
  KktMeasure measure;
  // Stationarity: grad f + J'lambda - z_L + z_U, the cones through their
  // own duals (-z on (tau, beta), the rows G = -I of the cone).
  Eigen::VectorXd residual = point.gradient - multipliers.bound_lower + multipliers.bound_upper;
  for (size_t k = 0; k < jacobian_structure_.size(); ++k) {
    const SparseEntry& entry = jacobian_structure_[k];
    if (cone_of_row_[static_cast<size_t>(entry.row)] >= 0) continue;
    residual[entry.col] += multipliers.constraints[entry.row] * point.jacobian_values[static_cast<Eigen::Index>(k)];
  }
  double complementarity = 0;
  for (size_t c = 0; c < cones_.size(); ++c) {
    const Eigen::VectorXd& dual = multipliers.cones[c];
    residual[cones_[c].bound_variable] -= dual[0];
    double product = dual[0] * point.w[cones_[c].bound_variable];
    for (size_t j = 0; j < cones_[c].vector_variables.size(); ++j) {
      const int v = cones_[c].vector_variables[j];
      residual[v] -= dual[static_cast<Eigen::Index>(j + 1)];
      product += dual[static_cast<Eigen::Index>(j + 1)] * point.w[v];
    }
    complementarity = std::max(complementarity, std::abs(product));
  }
  double violation = 0;
  for (int r = 0; r < m_; ++r) {
    const double value = point.constraints[r], lambda = multipliers.constraints[r];
    if (cone_of_row_[static_cast<size_t>(r)] >= 0) continue;
    violation = std::max({violation, value - g_upper_[r], g_lower_[r] - value});
    if (g_lower_[r] == g_upper_[r]) continue;
    // lambda > 0 prices the upper side, lambda < 0 the lower one.
    if (lambda > 0) complementarity = std::max(complementarity, lambda * std::abs(g_upper_[r] - value));
    if (lambda < 0) complementarity = std::max(complementarity, -lambda * std::abs(value - g_lower_[r]));
  }
  for (const SecondOrderConeRow& cone : cones_) {
    double squared = 0;
    for (int v : cone.vector_variables) squared += point.w[v] * point.w[v];
    violation = std::max(violation, std::sqrt(squared) - point.w[cone.bound_variable]);
  }
  for (int i = 0; i < n_; ++i) {
    violation = std::max({violation, point.w[i] - w_upper_[i], w_lower_[i] - point.w[i]});
    if (std::isfinite(w_upper_[i])) {
      complementarity = std::max(complementarity, multipliers.bound_upper[i] * std::abs(w_upper_[i] - point.w[i]));
    }
    if (std::isfinite(w_lower_[i])) {
      complementarity = std::max(complementarity, multipliers.bound_lower[i] * std::abs(point.w[i] - w_lower_[i]));
    }
  }
  const double count = std::max(1, m_ + 2 * n_);
  double multiplier_sum = multipliers.constraints.lpNorm<1>() + multipliers.bound_lower.lpNorm<1>() +
                          multipliers.bound_upper.lpNorm<1>();
  const double scale = std::max(kMultiplierScale, multiplier_sum / count) / kMultiplierScale;
  measure.stationarity = (residual.size() ? residual.lpNorm<Eigen::Infinity>() : 0.0) / scale;
  measure.violation = std::max(0.0, violation);
  measure.complementarity = complementarity / scale;
  measure.overall = std::max({measure.stationarity, measure.violation, measure.complementarity});
  return measure;
}

}  // namespace drc::sqp_internal
