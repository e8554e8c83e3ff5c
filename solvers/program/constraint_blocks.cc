#include "solvers/program/constraint_blocks.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/linear_constraint.h"

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Appends blocks and auxiliaries in order, numbering rows and variables on
// from the constraint's first ones.
class Layout {
 public:
  Layout(int first_row, int first_auxiliary) : next_row_(first_row), next_auxiliary_(first_auxiliary) {}

  void Add(RowBlock block) {
    if (block.linear.rows() == 0) block.linear.resize(block.num_rows(), 0);
    block.first_row = next_row_;
    next_row_ += block.num_rows();
    result_.blocks.push_back(std::move(block));
  }

  int AddAuxiliaries(int count, double lower, double upper, double initial) {
    const int first = next_auxiliary_;
    result_.auxiliaries.push_back(AuxiliaryVariables{first, count, lower, upper, initial});
    next_auxiliary_ += count;
    return first;
  }

  ConstraintBlocks Take() { return std::move(result_); }

 private:
  int next_row_;
  int next_auxiliary_;
  ConstraintBlocks result_;
};

RowBlock ValueBlock(const ProgramConstraint& constraint, const UncertainConstraint& c, const Eigen::MatrixXd& points,
                    double upper) {
  RowBlock block;
  block.function = RowBlock::Function::kValue;
  block.constraint = &c;
  block.variables = constraint.variables;
  block.points = points;
  block.lower = Eigen::VectorXd::Constant(points.rows(), -kInfinity);
  block.upper = Eigen::VectorXd::Constant(points.rows(), upper);
  return block;
}

void LayOutPlain(const ProgramConstraint& constraint, Layout* layout) {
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
  layout->Add(std::move(block));
}

void LayOutGradient(const ProgramConstraint& constraint, const Eigen::VectorXd& start, Layout* layout) {
  const RobustCounterpart& robust = *constraint.robust;
  const UncertainConstraint& c = robust.constraint();
  const int num_scenarios = static_cast<int>(robust.scenarios().rows());
  // C(x, xi_j) + s <= 0 and eps ||grad_xi C(x, xi_l)|| - s <= 0.
  double largest_norm = 0;
  for (int l = 0; start.size() > 0 && l < num_scenarios; ++l) {
    largest_norm = std::max(largest_norm, EvalGradientNorm(c, start, robust.scenarios().row(l).transpose(), false).norm);
  }
  const int s = layout->AddAuxiliaries(1, 0, kInfinity, robust.method().epsilon * largest_norm);
  RowBlock values = ValueBlock(constraint, c, robust.scenarios(), 0);
  values.linear_variables = {s};
  values.linear = Eigen::MatrixXd::Ones(num_scenarios, 1);
  layout->Add(std::move(values));
  RowBlock norms = ValueBlock(constraint, c, robust.scenarios(), 0);
  norms.function = RowBlock::Function::kGradientNorm;
  norms.scale = robust.method().epsilon;
  norms.linear_variables = {s};
  norms.linear = -Eigen::MatrixXd::Ones(num_scenarios, 1);
  layout->Add(std::move(norms));
}

void LayOutKernel(const ProgramConstraint& constraint, const Eigen::VectorXd& start, Layout* layout) {
  const RobustCounterpart& robust = *constraint.robust;
  const KernelBasis& basis = *robust.kernel_basis();
  const int num_scenarios = static_cast<int>(robust.scenarios().rows());
  const double f0_start =
      start.size() > 0 ? robust.ConstraintAtSupport(start).maxCoeff() + kConstantMajorantMargin : 0.0;
  const int f0 = layout->AddAuxiliaries(1, -kInfinity, kInfinity, f0_start);
  layout->AddAuxiliaries(num_scenarios, -kInfinity, kInfinity, 0);
  const int tau = layout->AddAuxiliaries(1, 0, kInfinity, 1);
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
  layout->Add(std::move(majorant_at_scenarios));
  // C(x, z_s) - h(z_s) <= 0.
  const Eigen::Index num_support = basis.support_points.rows();
  RowBlock majorizes = ValueBlock(constraint, robust.constraint(), basis.support_points, 0);
  majorizes.linear_variables = f0_beta;
  majorizes.linear.resize(num_support, num_scenarios + 1);
  majorizes.linear << -Eigen::VectorXd::Ones(num_support), -basis.support_features;
  layout->Add(std::move(majorizes));
  // ||beta|| - tau <= 0 (smoothed), bounding ||h||_H.
  RowBlock norm;
  norm.function = RowBlock::Function::kNorm;
  norm.variables = beta;
  norm.linear_variables = {tau};
  norm.linear = -Eigen::MatrixXd::Ones(1, 1);
  norm.lower = Eigen::VectorXd::Constant(1, -kInfinity);
  norm.upper = Eigen::VectorXd::Zero(1);
  layout->Add(std::move(norm));
}

void LayOutRobust(const ProgramConstraint& constraint, const Eigen::VectorXd& start, Layout* layout) {
  const RobustCounterpart& robust = *constraint.robust;
  if (const LinearTighteningResult* closed = robust.linear_closed_form()) {
    RowBlock block;
    block.linear_variables = constraint.variables;
    block.linear = closed->a.transpose();
    block.lower = Eigen::VectorXd::Constant(1, -kInfinity);
    block.upper = Eigen::VectorXd::Constant(1, closed->b_tightened);
    layout->Add(std::move(block));
    return;
  }
  switch (robust.method().kind) {
    case RobustMethodKind::kScenario:
      layout->Add(ValueBlock(constraint, robust.constraint(), robust.scenarios(), 0));
      return;
    case RobustMethodKind::kRkhsNorm:
      layout->Add(ValueBlock(constraint, robust.constraint(), robust.scenarios(), -robust.rkhs_tightening()));
      return;
    case RobustMethodKind::kGradient:
      LayOutGradient(constraint, start, layout);
      return;
    case RobustMethodKind::kKernel:
      LayOutKernel(constraint, start, layout);
      return;
  }
}

}  // namespace

bool SameStructure(const RowBlock& left, const RowBlock& right) {
  return left.function == right.function && left.variables == right.variables &&
         left.linear_variables == right.linear_variables && left.num_rows() == right.num_rows() &&
         left.points.cols() == right.points.cols();
}

int ConstraintBlocks::num_rows() const {
  int rows = 0;
  for (const RowBlock& block : blocks) rows += block.num_rows();
  return rows;
}

int ConstraintBlocks::num_auxiliaries() const {
  int count = 0;
  for (const AuxiliaryVariables& range : auxiliaries) count += range.count;
  return count;
}

ConstraintBlocks LayOutConstraint(const ProgramConstraint& constraint, const Eigen::VectorXd& start, int first_row,
                                  int first_auxiliary) {
  Layout layout(first_row, first_auxiliary);
  if (constraint.robust) {
    LayOutRobust(constraint, start, &layout);
  } else {
    LayOutPlain(constraint, &layout);
  }
  return layout.Take();
}

}  // namespace drc
