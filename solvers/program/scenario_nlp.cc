#include "solvers/program/scenario_nlp.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/robust/smoothed_norm.h"

namespace drc {
namespace {

Eigen::VectorXd Gather(const Eigen::VectorXd& w, const std::vector<int>& indices) {
  Eigen::VectorXd out(indices.size());
  for (size_t i = 0; i < indices.size(); ++i) out[static_cast<Eigen::Index>(i)] = w[indices[i]];
  return out;
}

// Lower-triangle pairs over `variables` (global indices), in a fixed order
// shared by the structure and the values.
void AppendLowerTriangle(const std::vector<int>& variables, std::vector<SparseEntry>* entries) {
  for (size_t a = 0; a < variables.size(); ++a) {
    for (size_t b = 0; b <= a; ++b) {
      entries->push_back({std::max(variables[a], variables[b]), std::min(variables[a], variables[b])});
    }
  }
}

double* AppendLowerTriangleValues(const Eigen::MatrixXd& matrix, double* values) {
  for (Eigen::Index a = 0; a < matrix.rows(); ++a) {
    for (Eigen::Index b = 0; b <= a; ++b) *values++ = matrix(a, b);
  }
  return values;
}

}  // namespace

ScenarioNlp::ScenarioNlp(const ScenarioProgram& program)
    : program_(program),
      lower_(program.lower()),
      upper_(program.upper()),
      initial_(program.initial_guess()),
      linear_(program.objective_linear()),
      constant_(program.objective_constant()) {
  const int n = program.num_variables();
  num_variables_ = n;
  objective_variables_.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) objective_variables_[static_cast<size_t>(i)] = i;
  for (const ProgramConstraint& constraint : program.constraints()) {
    constraint_starts_.push_back({blocks_.size(), num_variables_});
    // Only a robust constraint's auxiliaries start from its variables' start.
    const Eigen::VectorXd x_start = initial_.cwiseMax(lower_).cwiseMin(upper_);
    const Eigen::VectorXd start = constraint.robust ? Gather(x_start, constraint.variables) : Eigen::VectorXd();
    ConstraintBlocks laid_out = LayOutConstraint(constraint, start, num_rows_, num_variables_);
    for (const AuxiliaryVariables& auxiliaries : laid_out.auxiliaries) AppendAuxiliaries(auxiliaries);
    num_rows_ += laid_out.num_rows();
    std::move(laid_out.blocks.begin(), laid_out.blocks.end(), std::back_inserter(blocks_));
  }
}

void ScenarioNlp::AppendAuxiliaries(const AuxiliaryVariables& auxiliaries) {
  const Eigen::Index old = aux_lower_.size();
  const int count = auxiliaries.count;
  aux_lower_.conservativeResize(old + count);
  aux_upper_.conservativeResize(old + count);
  aux_initial_.conservativeResize(old + count);
  aux_lower_.tail(count).setConstant(auxiliaries.lower);
  aux_upper_.tail(count).setConstant(auxiliaries.upper);
  aux_initial_.tail(count).setConstant(auxiliaries.initial);
  num_variables_ += count;
}

ScenarioNlp::ConstraintRange ScenarioNlp::RangeOf(size_t position) const {
  const bool last = position + 1 == constraint_starts_.size();
  ConstraintRange range;
  range.first_block = constraint_starts_[position].first;
  range.end_block = last ? blocks_.size() : constraint_starts_[position + 1].first;
  range.first_auxiliary = constraint_starts_[position].second;
  range.end_auxiliary = last ? num_variables_ : constraint_starts_[position + 1].second;
  return range;
}

StatusOr<ScenarioNlp::ConstraintSpan> ScenarioNlp::SpanOf(int index) const {
  if (index < 0 || index >= static_cast<int>(constraint_starts_.size())) {
    return Status(StatusCode::kInternal, "no constraint " + std::to_string(index));
  }
  const ConstraintRange range = RangeOf(static_cast<size_t>(index));
  const int end_row = range.end_block == blocks_.size() ? num_rows_ : blocks_[range.end_block].first_row;
  ConstraintSpan span;
  span.first_row = blocks_[range.first_block].first_row;
  span.num_rows = end_row - span.first_row;
  span.first_auxiliary = range.first_auxiliary;
  span.num_auxiliaries = range.end_auxiliary - range.first_auxiliary;
  return span;
}

Status ScenarioNlp::UpdateRobustConstraint(int index, const ProgramConstraint& constraint) {
  if (index < 0 || index >= static_cast<int>(constraint_starts_.size()) || !constraint.robust) {
    return Status(StatusCode::kInternal, "no robust constraint " + std::to_string(index) + " to update");
  }
  const auto [first_block, end_block, first_auxiliary, end_auxiliary] = RangeOf(static_cast<size_t>(index));
  // The auxiliaries keep their starts, so none are computed.
  ConstraintBlocks laid_out =
      LayOutConstraint(constraint, Eigen::VectorXd(), blocks_[first_block].first_row, first_auxiliary);
  bool same = laid_out.blocks.size() == end_block - first_block &&
              laid_out.num_auxiliaries() == end_auxiliary - first_auxiliary;
  for (size_t k = 0; same && k < laid_out.blocks.size(); ++k) same = SameStructure(laid_out.blocks[k], blocks_[first_block + k]);
  if (!same) return Status(StatusCode::kInternal, "the new constraint data changes the program's structure");
  std::move(laid_out.blocks.begin(), laid_out.blocks.end(), blocks_.begin() + static_cast<std::ptrdiff_t>(first_block));
  return Status();
}

Status ScenarioNlp::SetPlainBounds(int index, double lower, double upper) {
  if (index < 0 || index >= static_cast<int>(constraint_starts_.size())) {
    return Status(StatusCode::kInternal, "no constraint " + std::to_string(index));
  }
  RowBlock& block = blocks_[constraint_starts_[static_cast<size_t>(index)].first];
  if (block.num_rows() != 1) return Status(StatusCode::kInternal, "not a plain constraint");
  block.lower[0] = lower;
  block.upper[0] = upper;
  return Status();
}

Status ScenarioNlp::SetVariableBounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  if (lower.size() != lower_.size() || upper.size() != upper_.size() || (lower.array() > upper.array()).any()) {
    return Status(StatusCode::kInternal, "variable bounds do not fit the program");
  }
  lower_ = lower;
  upper_ = upper;
  return Status();
}

Status ScenarioNlp::SetObjectiveLinear(const Eigen::VectorXd& linear, double constant) {
  if (linear.size() != linear_.size() || program_.objective() != nullptr) {
    return Status(StatusCode::kInternal, "the objective is not quadratic over these variables");
  }
  linear_ = linear;
  constant_ = constant;
  return Status();
}

Status ScenarioNlp::SetInitialGuess(const Eigen::VectorXd& initial) {
  if (initial.size() != initial_.size()) return Status(StatusCode::kInternal, "initial guess has the wrong size");
  initial_ = initial;
  return Status();
}

void ScenarioNlp::Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
                         Eigen::VectorXd* g_upper) const {
  const int n = program_.num_variables();
  w_lower->resize(num_variables_);
  w_upper->resize(num_variables_);
  w_lower->head(n) = lower_;
  w_upper->head(n) = upper_;
  w_lower->tail(num_variables_ - n) = aux_lower_;
  w_upper->tail(num_variables_ - n) = aux_upper_;
  g_lower->resize(num_rows_);
  g_upper->resize(num_rows_);
  for (const RowBlock& block : blocks_) {
    g_lower->segment(block.first_row, block.num_rows()) = block.lower;
    g_upper->segment(block.first_row, block.num_rows()) = block.upper;
  }
}

Eigen::VectorXd ScenarioNlp::InitialGuess() const {
  const int n = program_.num_variables();
  Eigen::VectorXd w(num_variables_);
  w.head(n) = initial_.cwiseMax(lower_).cwiseMin(upper_);
  w.tail(num_variables_ - n) = aux_initial_.head(num_variables_ - n);
  // A majorant laid out for another start (or for constraint data updated
  // since) can be far below C at this one; refit it here.
  for (size_t index = 0; index < constraint_starts_.size(); ++index) {
    (void)FitConstantMajorant(static_cast<int>(index), &w);
  }
  return w;
}

Status ScenarioNlp::FitConstantMajorant(int index, Eigen::VectorXd* w) const {
  if (index < 0 || index >= static_cast<int>(constraint_starts_.size()) || w->size() != num_variables_) {
    return Status(StatusCode::kInternal, "no constraint " + std::to_string(index) + " to fit a majorant to");
  }
  const ProgramConstraint& constraint = program_.constraints()[static_cast<size_t>(index)];
  if (!constraint.robust || constraint.robust->linear_closed_form() != nullptr ||
      constraint.robust->method().kind != RobustMethodKind::kKernel) {
    return Status();
  }
  const ConstraintRange range = RangeOf(static_cast<size_t>(index));
  const RowBlock& majorizes = blocks_[range.first_block + kKernelMajorizesBlock];
  const Eigen::VectorXd x = Gather(*w, majorizes.variables);
  double largest = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < majorizes.num_rows(); ++r) {
    largest = std::max(largest, majorizes.constraint->Eval(x, majorizes.points.row(r).transpose()));
  }
  // f0 and beta; tau is the last auxiliary.
  w->segment(range.first_auxiliary, range.end_auxiliary - range.first_auxiliary - 1).setZero();
  (*w)[range.first_auxiliary] = largest + kConstantMajorantMargin;
  return Status();
}

StatusOr<double> ScenarioNlp::RowViolation(int index, const Eigen::VectorXd& w) const {
  if (index < 0 || index >= static_cast<int>(constraint_starts_.size()) || w.size() != num_variables_) {
    return Status(StatusCode::kInternal, "no constraint " + std::to_string(index) + " to measure");
  }
  const ConstraintRange range = RangeOf(static_cast<size_t>(index));
  Eigen::VectorXd values(num_rows_);  // only this constraint's rows are filled
  EvaluateBlocks(range.first_block, range.end_block, w, &values, nullptr);
  double violation = 0;
  for (size_t b = range.first_block; b < range.end_block; ++b) {
    const RowBlock& block = blocks_[b];
    for (int r = 0; r < block.num_rows(); ++r) {
      const double value = values[block.first_row + r];
      violation = std::max({violation, value - block.upper[r], block.lower[r] - value});
    }
  }
  return violation;
}

std::vector<SparseEntry> ScenarioNlp::JacobianStructure() const {
  std::vector<SparseEntry> entries;
  for (const RowBlock& block : blocks_) {
    for (int r = 0; r < block.num_rows(); ++r) {
      for (int v : block.variables) entries.push_back({block.first_row + r, v});
      for (int v : block.linear_variables) entries.push_back({block.first_row + r, v});
    }
  }
  return entries;
}

std::vector<SparseEntry> ScenarioNlp::HessianStructure() const {
  std::vector<SparseEntry> entries;
  const Eigen::MatrixXd& hessian = program_.objective_hessian();
  if (program_.objective() != nullptr) {
    AppendLowerTriangle(objective_variables_, &entries);
  } else {
    for (int i = 0; i < hessian.rows(); ++i) {
      for (int j = 0; j <= i; ++j) {
        if (hessian(i, j) != 0) entries.push_back({i, j});
      }
    }
  }
  for (const RowBlock& block : blocks_) {
    if (block.function != RowBlock::Function::kNone) AppendLowerTriangle(block.variables, &entries);
  }
  return entries;
}

std::vector<SecondOrderConeRow> ScenarioNlp::SecondOrderConeRows() const {
  std::vector<SecondOrderConeRow> cones;
  for (const RowBlock& block : blocks_) {
    // Laid out as SmoothedNorm(beta) - tau <= 0 (constraint_blocks.cc).
    if (block.function != RowBlock::Function::kNorm) continue;
    cones.push_back({block.first_row, block.variables, block.linear_variables.at(0)});
  }
  return cones;
}

bool ScenarioNlp::Objective(const Eigen::VectorXd& w, double* value) const {
  const int n = program_.num_variables();
  if (program_.objective() != nullptr) {
    *value = program_.objective()->Eval(w.head(n), Eigen::VectorXd());
  } else {
    const auto x = w.head(n);
    *value = 0.5 * x.dot(program_.objective_hessian() * x) + linear_.dot(x) + constant_;
  }
  return std::isfinite(*value);
}

bool ScenarioNlp::ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* gradient) const {
  const int n = program_.num_variables();
  *gradient = Eigen::VectorXd::Zero(num_variables_);
  if (program_.objective() != nullptr) {
    gradient->head(n) = EvalGradientInX(*program_.objective(), w.head(n), Eigen::VectorXd()).grad_x;
  } else {
    gradient->head(n) = program_.objective_hessian() * w.head(n) + linear_;
  }
  return true;
}

bool ScenarioNlp::Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const {
  EvaluateRows(w, values, nullptr);
  return true;
}

bool ScenarioNlp::JacobianValues(const Eigen::VectorXd& w, double* values) const {
  EvaluateRows(w, nullptr, values);
  return true;
}

bool ScenarioNlp::ConstraintsAndJacobian(const Eigen::VectorXd& w, Eigen::VectorXd* values, double* jacobian) const {
  EvaluateRows(w, values, jacobian);
  return true;
}

void ScenarioNlp::EvaluateRows(const Eigen::VectorXd& w, Eigen::VectorXd* values, double* jacobian) const {
  if (values != nullptr) values->resize(num_rows_);
  EvaluateBlocks(0, blocks_.size(), w, values, jacobian);
}

void ScenarioNlp::EvaluateBlocks(size_t first_block, size_t end_block, const Eigen::VectorXd& w,
                                 Eigen::VectorXd* values, double* jacobian) const {
  Eigen::VectorXd xi;  // one row's point, reused: a row expression would allocate per call
  auto put_gradient = [&jacobian](const Eigen::VectorXd& gradient, double scale) {
    for (Eigen::Index i = 0; i < gradient.size(); ++i) *jacobian++ = scale * gradient[i];
  };
  for (size_t b = first_block; b < end_block; ++b) {
    const RowBlock& block = blocks_[b];
    const Eigen::VectorXd x = Gather(w, block.variables);
    const Eigen::VectorXd aux = values != nullptr ? Gather(w, block.linear_variables) : Eigen::VectorXd();
    for (int r = 0; r < block.num_rows(); ++r) {
      if (block.points.cols() > 0) xi = block.points.row(r).transpose();
      double value = 0;
      switch (block.function) {
        case RowBlock::Function::kNone: break;
        case RowBlock::Function::kValue:
          if (jacobian == nullptr) {
            value = block.constraint->Eval(x, xi);
          } else {
            const ConstraintGradientInX row = EvalGradientInX(*block.constraint, x, xi);
            value = row.value;
            put_gradient(row.grad_x, 1.0);
          }
          break;
        case RowBlock::Function::kGradientNorm: {
          const GradientNormInX row = EvalGradientNorm(*block.constraint, x, xi, false);
          value = block.scale * row.norm;
          if (jacobian != nullptr) put_gradient(row.grad_x, block.scale);
          break;
        }
        case RowBlock::Function::kNorm:
          value = SmoothedNorm(x);
          if (jacobian != nullptr) put_gradient(x, 1 / value);
          break;
      }
      if (jacobian != nullptr) {
        for (Eigen::Index a = 0; a < block.linear.cols(); ++a) *jacobian++ = block.linear(r, a);
      }
      if (values != nullptr) {
        if (block.linear.cols() > 0) value += block.linear.row(r).dot(aux);
        (*values)[block.first_row + r] = value;
      }
    }
  }
}

bool ScenarioNlp::HessianValues(const Eigen::VectorXd& w, double objective_factor,
                                const Eigen::VectorXd& multipliers, double* values) const {
  const int n = program_.num_variables();
  if (program_.objective() != nullptr) {
    const Eigen::MatrixXd hessian =
        objective_factor * EvalHessianInX(*program_.objective(), w.head(n), Eigen::VectorXd()).hess_x;
    values = AppendLowerTriangleValues(hessian, values);
  } else {
    const Eigen::MatrixXd& hessian = program_.objective_hessian();
    for (int i = 0; i < hessian.rows(); ++i) {
      for (int j = 0; j <= i; ++j) {
        if (hessian(i, j) != 0) *values++ = objective_factor * hessian(i, j);
      }
    }
  }
  for (const RowBlock& block : blocks_) {
    if (block.function == RowBlock::Function::kNone) continue;
    const Eigen::VectorXd x = Gather(w, block.variables);
    const Eigen::Index k = x.size();
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, k);
    for (int r = 0; r < block.num_rows(); ++r) {
      const double weight = multipliers[block.first_row + r];
      if (weight == 0) continue;
      switch (block.function) {
        case RowBlock::Function::kNone: break;
        case RowBlock::Function::kValue:
          sum += weight * EvalHessianInX(*block.constraint, x, block.points.row(r).transpose()).hess_x;
          break;
        case RowBlock::Function::kGradientNorm:
          sum += weight * block.scale *
                 EvalGradientNorm(*block.constraint, x, block.points.row(r).transpose(), true).hess_x;
          break;
        case RowBlock::Function::kNorm:
          sum += weight * SmoothedNormHessian(x);
          break;
      }
    }
    values = AppendLowerTriangleValues(sum, values);
  }
  return true;
}

}  // namespace drc
