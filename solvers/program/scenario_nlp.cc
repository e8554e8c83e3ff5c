#include "solvers/program/scenario_nlp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/robust/smoothed_norm.h"

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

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
    if (constraint.robust) {
      AddRobust(constraint);
      continue;
    }
    RowBlock block;
    const double upper = 0, lower = constraint.equality ? 0 : -kInfinity;
    if (const LinearConstraint* linear = constraint.plain->AsLinear()) {
      block.linear_variables = constraint.variables;
      block.linear = linear->a().transpose();
      block.lower = Eigen::VectorXd::Constant(1, lower + linear->b());
      block.upper = Eigen::VectorXd::Constant(1, upper + linear->b());
    } else {
      block.function = RowBlock::Function::kValue;
      block.constraint = constraint.plain.get();
      block.variables = constraint.variables;
      block.points = Eigen::MatrixXd(1, 0);
      block.lower = Eigen::VectorXd::Constant(1, lower);
      block.upper = Eigen::VectorXd::Constant(1, upper);
    }
    AddBlock(std::move(block));
  }
}

void ScenarioNlp::AddRobust(const ProgramConstraint& constraint) {
  const RobustCounterpart& robust = *constraint.robust;
  const UncertainConstraint& c = robust.constraint();
  const int num_scenarios = static_cast<int>(robust.scenarios().rows());
  const Eigen::VectorXd x0 = Gather(InitialGuess(), constraint.variables);
  auto value_block = [&](const Eigen::MatrixXd& points, double upper) {
    RowBlock block;
    block.function = RowBlock::Function::kValue;
    block.constraint = &c;
    block.variables = constraint.variables;
    block.points = points;
    block.lower = Eigen::VectorXd::Constant(points.rows(), -kInfinity);
    block.upper = Eigen::VectorXd::Constant(points.rows(), upper);
    return block;
  };
  if (const LinearTighteningResult* closed = robust.linear_closed_form()) {
    RowBlock block;
    block.linear_variables = constraint.variables;
    block.linear = closed->a.transpose();
    block.lower = Eigen::VectorXd::Constant(1, -kInfinity);
    block.upper = Eigen::VectorXd::Constant(1, closed->b_tightened);
    AddBlock(std::move(block));
    return;
  }
  switch (robust.method().kind) {
    case RobustMethodKind::kScenario:
      AddBlock(value_block(robust.scenarios(), 0));
      break;
    case RobustMethodKind::kRkhsNorm:
      AddBlock(value_block(robust.scenarios(), -robust.rkhs_tightening()));
      break;
    case RobustMethodKind::kGradient: {
      // C(x, xi_j) + s <= 0 and eps ||grad_xi C(x, xi_l)|| - s <= 0.
      double start = 0;
      for (int l = 0; l < num_scenarios; ++l) {
        start = std::max(start, EvalGradientNorm(c, x0, robust.scenarios().row(l).transpose(), false).norm);
      }
      const int s = AddAuxiliary(1, 0, kInfinity, robust.method().epsilon * start);
      RowBlock values = value_block(robust.scenarios(), 0);
      values.linear_variables = {s};
      values.linear = Eigen::MatrixXd::Ones(num_scenarios, 1);
      AddBlock(std::move(values));
      RowBlock norms = value_block(robust.scenarios(), 0);
      norms.function = RowBlock::Function::kGradientNorm;
      norms.scale = robust.method().epsilon;
      norms.linear_variables = {s};
      norms.linear = -Eigen::MatrixXd::Ones(num_scenarios, 1);
      AddBlock(std::move(norms));
      break;
    }
    case RobustMethodKind::kKernel: {
      const KernelBasis& basis = *robust.kernel_basis();
      const int f0 = AddAuxiliary(1, -kInfinity, kInfinity, robust.ConstraintAtSupport(x0).maxCoeff() + 1e-3);
      AddAuxiliary(num_scenarios, -kInfinity, kInfinity, 0);
      const int tau = AddAuxiliary(1, 0, kInfinity, 1);
      std::vector<int> f0_beta, beta;
      for (int l = 0; l <= num_scenarios; ++l) f0_beta.push_back(f0 + l);
      for (int l = 1; l <= num_scenarios; ++l) beta.push_back(f0 + l);
      // h(xi_j) + eps tau <= 0, h = f0 + features . beta.
      RowBlock majorant_at_scenarios;
      majorant_at_scenarios.linear_variables = f0_beta;
      majorant_at_scenarios.linear_variables.push_back(tau);
      majorant_at_scenarios.linear.resize(num_scenarios, num_scenarios + 2);
      majorant_at_scenarios.linear << Eigen::VectorXd::Ones(num_scenarios), basis.scenario_features(),
          Eigen::VectorXd::Constant(num_scenarios, basis.epsilon);
      majorant_at_scenarios.lower = Eigen::VectorXd::Constant(num_scenarios, -kInfinity);
      majorant_at_scenarios.upper = Eigen::VectorXd::Zero(num_scenarios);
      AddBlock(std::move(majorant_at_scenarios));
      // C(x, z_s) - h(z_s) <= 0.
      const Eigen::Index num_support = basis.support_points.rows();
      RowBlock majorizes = value_block(basis.support_points, 0);
      majorizes.linear_variables = f0_beta;
      majorizes.linear.resize(num_support, num_scenarios + 1);
      majorizes.linear << -Eigen::VectorXd::Ones(num_support), -basis.support_features;
      AddBlock(std::move(majorizes));
      // ||beta|| - tau <= 0 (smoothed), bounding ||h||_H.
      RowBlock norm;
      norm.function = RowBlock::Function::kNorm;
      norm.variables = beta;
      norm.linear_variables = {tau};
      norm.linear = -Eigen::MatrixXd::Ones(1, 1);
      norm.lower = Eigen::VectorXd::Constant(1, -kInfinity);
      norm.upper = Eigen::VectorXd::Zero(1);
      AddBlock(std::move(norm));
      break;
    }
  }
}

int ScenarioNlp::AddAuxiliary(int count, double lower, double upper, double initial) {
  if (updating_) {
    // The same auxiliaries again: structure is fixed, only data may change.
    const int first = update_next_auxiliary_;
    update_next_auxiliary_ += count;
    if (update_next_auxiliary_ > num_variables_) update_failed_ = true;
    return first;
  }
  const int first = num_variables_;
  const Eigen::Index old = aux_lower_.size();
  aux_lower_.conservativeResize(old + count);
  aux_upper_.conservativeResize(old + count);
  aux_initial_.conservativeResize(old + count);
  aux_lower_.tail(count).setConstant(lower);
  aux_upper_.tail(count).setConstant(upper);
  aux_initial_.tail(count).setConstant(initial);
  num_variables_ += count;
  return first;
}

void ScenarioNlp::AddBlock(RowBlock block) {
  if (block.linear.rows() == 0) block.linear.resize(block.num_rows(), 0);
  if (updating_) {
    if (update_next_block_ >= blocks_.size()) {
      update_failed_ = true;
      return;
    }
    const RowBlock& old = blocks_[update_next_block_++];
    if (old.function != block.function || old.variables != block.variables ||
        old.linear_variables != block.linear_variables || old.num_rows() != block.num_rows() ||
        old.points.cols() != block.points.cols()) {
      update_failed_ = true;
      return;
    }
    // Staged, so that a failed update leaves the program as it was.
    block.first_row = old.first_row;
    pending_blocks_.push_back(std::move(block));
    return;
  }
  block.first_row = num_rows_;
  num_rows_ += block.num_rows();
  blocks_.push_back(std::move(block));
}

Status ScenarioNlp::UpdateRobustConstraint(int index, const ProgramConstraint& constraint) {
  if (index < 0 || index >= static_cast<int>(constraint_starts_.size()) || !constraint.robust) {
    return Status(StatusCode::kInternal, "no robust constraint " + std::to_string(index) + " to update");
  }
  updating_ = true;
  update_failed_ = false;
  update_next_block_ = constraint_starts_[static_cast<size_t>(index)].first;
  update_next_auxiliary_ = constraint_starts_[static_cast<size_t>(index)].second;
  pending_blocks_.clear();
  AddRobust(constraint);
  updating_ = false;
  const size_t first = constraint_starts_[static_cast<size_t>(index)].first;
  const size_t end = static_cast<size_t>(index) + 1 < constraint_starts_.size()
                         ? constraint_starts_[static_cast<size_t>(index) + 1].first
                         : blocks_.size();
  if (update_failed_ || first + pending_blocks_.size() != end) {
    return Status(StatusCode::kInternal, "the new constraint data changes the program's structure");
  }
  std::move(pending_blocks_.begin(), pending_blocks_.end(), blocks_.begin() + static_cast<std::ptrdiff_t>(first));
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
  return w;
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
  values->resize(num_rows_);
  for (const RowBlock& block : blocks_) {
    const Eigen::VectorXd x = Gather(w, block.variables);
    const Eigen::VectorXd aux = Gather(w, block.linear_variables);
    for (int r = 0; r < block.num_rows(); ++r) {
      double value = block.linear.cols() > 0 ? block.linear.row(r).dot(aux) : 0.0;
      switch (block.function) {
        case RowBlock::Function::kNone: break;
        case RowBlock::Function::kValue:
          value += block.constraint->Eval(x, block.points.row(r).transpose());
          break;
        case RowBlock::Function::kGradientNorm:
          value += block.scale * EvalGradientNorm(*block.constraint, x, block.points.row(r).transpose(), false).norm;
          break;
        case RowBlock::Function::kNorm:
          value += SmoothedNorm(x);
          break;
      }
      (*values)[block.first_row + r] = value;
    }
  }
  return true;
}

bool ScenarioNlp::JacobianValues(const Eigen::VectorXd& w, double* values) const {
  for (const RowBlock& block : blocks_) {
    const Eigen::VectorXd x = Gather(w, block.variables);
    for (int r = 0; r < block.num_rows(); ++r) {
      switch (block.function) {
        case RowBlock::Function::kNone: break;
        case RowBlock::Function::kValue: {
          const Eigen::VectorXd g = EvalGradientInX(*block.constraint, x, block.points.row(r).transpose()).grad_x;
          values = std::copy(g.data(), g.data() + g.size(), values);
          break;
        }
        case RowBlock::Function::kGradientNorm: {
          const Eigen::VectorXd g =
              block.scale * EvalGradientNorm(*block.constraint, x, block.points.row(r).transpose(), false).grad_x;
          values = std::copy(g.data(), g.data() + g.size(), values);
          break;
        }
        case RowBlock::Function::kNorm: {
          const Eigen::VectorXd g = SmoothedNormGradient(x);
          values = std::copy(g.data(), g.data() + g.size(), values);
          break;
        }
      }
      for (Eigen::Index a = 0; a < block.linear.cols(); ++a) *values++ = block.linear(r, a);
    }
  }
  return true;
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
