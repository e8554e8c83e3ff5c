#include "solvers/program/constraint_blocks.h"

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::shared_ptr<const UncertainConstraint> Expression(const std::string& text, int n, int m) {
  auto built = ExpressionConstraint::Create(text, n, m);
  EXPECT_TRUE(built.ok()) << built.status().ToString();
  return std::move(*built);
}

ProgramConstraint Robust(std::shared_ptr<const UncertainConstraint> constraint, const Eigen::MatrixXd& scenarios,
                         RobustMethodKind kind, double epsilon, std::vector<int> variables) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  StatusOr<RobustCounterpart> counterpart = RobustCounterpart::Create(std::move(constraint), scenarios, method);
  EXPECT_TRUE(counterpart.ok()) << counterpart.status().ToString();
  ProgramConstraint program_constraint;
  program_constraint.robust = std::make_shared<const RobustCounterpart>(std::move(*counterpart));
  program_constraint.variables = std::move(variables);
  return program_constraint;
}

Eigen::MatrixXd ThreeScenarios() { return (Eigen::MatrixXd(3, 1) << 0.1, 0.3, -0.2).finished(); }

// Rows are numbered on from first_row without gaps, block after block.
void ExpectConsecutiveRows(const ConstraintBlocks& laid_out, int first_row) {
  int next = first_row;
  for (const RowBlock& block : laid_out.blocks) {
    EXPECT_EQ(block.first_row, next);
    EXPECT_EQ(block.linear.rows(), block.num_rows());
    EXPECT_EQ(block.linear.cols(), static_cast<Eigen::Index>(block.linear_variables.size()));
    next += block.num_rows();
  }
  EXPECT_EQ(laid_out.num_rows(), next - first_row);
}

TEST(LayOutConstraint, PlainLinearIsOneLinearRowWithTheRightHandSideInItsBounds) {
  ProgramConstraint constraint;
  constraint.plain = *LinearConstraint::CreatePlain(Eigen::Vector2d(1, -2), 3);
  constraint.variables = {4, 1};
  constraint.equality = true;
  const ConstraintBlocks laid_out = LayOutConstraint(constraint, Eigen::VectorXd(), 7, 9);
  ASSERT_EQ(laid_out.blocks.size(), 1u);
  EXPECT_TRUE(laid_out.auxiliaries.empty());
  const RowBlock& row = laid_out.blocks[0];
  EXPECT_EQ(row.function, RowBlock::Function::kNone);
  EXPECT_EQ(row.first_row, 7);
  EXPECT_EQ(row.linear_variables, (std::vector<int>{4, 1}));
  EXPECT_EQ(row.linear, (Eigen::MatrixXd(1, 2) << 1, -2).finished());
  EXPECT_EQ(row.lower[0], 3);
  EXPECT_EQ(row.upper[0], 3);
}

TEST(LayOutConstraint, PlainNonlinearInequalityIsOneValueRow) {
  ProgramConstraint constraint;
  constraint.plain = Expression("x1^2 + x2^2 - 1", 2, 0);
  constraint.variables = {0, 1};
  const ConstraintBlocks laid_out = LayOutConstraint(constraint, Eigen::VectorXd(), 0, 2);
  ASSERT_EQ(laid_out.blocks.size(), 1u);
  const RowBlock& row = laid_out.blocks[0];
  EXPECT_EQ(row.function, RowBlock::Function::kValue);
  EXPECT_EQ(row.constraint, constraint.plain.get());
  EXPECT_EQ(row.variables, (std::vector<int>{0, 1}));
  EXPECT_EQ(row.points.rows(), 1);
  EXPECT_EQ(row.points.cols(), 0);
  EXPECT_EQ(row.lower[0], -kInfinity);
  EXPECT_EQ(row.upper[0], 0);
}

TEST(LayOutConstraint, ScenarioMethodIsOneValueRowPerScenario) {
  const ProgramConstraint constraint =
      Robust(Expression("x1 + xi1^2 - 1", 1, 1), ThreeScenarios(), RobustMethodKind::kScenario, 0, {2});
  const ConstraintBlocks laid_out = LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 5, 3);
  ASSERT_EQ(laid_out.blocks.size(), 1u);
  EXPECT_EQ(laid_out.num_auxiliaries(), 0);
  const RowBlock& rows = laid_out.blocks[0];
  EXPECT_EQ(rows.function, RowBlock::Function::kValue);
  EXPECT_EQ(rows.constraint, &constraint.robust->constraint());
  EXPECT_EQ(rows.points, ThreeScenarios());
  EXPECT_EQ(rows.upper, Eigen::VectorXd(Eigen::VectorXd::Zero(3)));
  ExpectConsecutiveRows(laid_out, 5);
}

TEST(LayOutConstraint, LinearClosedFormIsOneTightenedRow) {
  auto linear = std::shared_ptr<const UncertainConstraint>(
      *LinearConstraint::Create(Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1), 1));
  const ProgramConstraint constraint = Robust(linear, ThreeScenarios(), RobustMethodKind::kGradient, 0.2, {0});
  const ConstraintBlocks laid_out = LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 0, 1);
  ASSERT_EQ(laid_out.blocks.size(), 1u);
  EXPECT_EQ(laid_out.num_auxiliaries(), 0);
  EXPECT_EQ(laid_out.blocks[0].function, RowBlock::Function::kNone);
  // b - max_j xi_j - eps ||g|| = 1 - 0.3 - 0.2.
  EXPECT_NEAR(laid_out.blocks[0].upper[0], 0.5, 1e-15);
}

TEST(LayOutConstraint, GradientMethodAddsOneEpigraphVariableAndTwoBlocks) {
  // grad_xi C = 2 xi: the largest norm over the scenarios is 0.6 at xi = 0.3.
  const ProgramConstraint constraint =
      Robust(Expression("x1 + xi1^2 - 1", 1, 1), ThreeScenarios(), RobustMethodKind::kGradient, 0.5, {0});
  const ConstraintBlocks laid_out = LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 2, 4);
  ASSERT_EQ(laid_out.auxiliaries.size(), 1u);
  const AuxiliaryVariables& s = laid_out.auxiliaries[0];
  EXPECT_EQ(s.first, 4);
  EXPECT_EQ(s.count, 1);
  EXPECT_EQ(s.lower, 0);
  EXPECT_EQ(s.upper, kInfinity);
  EXPECT_NEAR(s.initial, 0.5 * 0.6, 1e-15);
  ASSERT_EQ(laid_out.blocks.size(), 2u);
  EXPECT_EQ(laid_out.blocks[0].function, RowBlock::Function::kValue);
  EXPECT_EQ(laid_out.blocks[0].linear_variables, (std::vector<int>{4}));
  EXPECT_EQ(laid_out.blocks[0].linear, Eigen::MatrixXd(Eigen::MatrixXd::Ones(3, 1)));
  EXPECT_EQ(laid_out.blocks[1].function, RowBlock::Function::kGradientNorm);
  EXPECT_EQ(laid_out.blocks[1].scale, 0.5);
  EXPECT_EQ(laid_out.blocks[1].linear, Eigen::MatrixXd(-Eigen::MatrixXd::Ones(3, 1)));
  ExpectConsecutiveRows(laid_out, 2);
  EXPECT_EQ(laid_out.num_rows(), 6);
}

TEST(LayOutConstraint, KernelMethodAddsF0BetaTauAndThreeBlocks) {
  const ProgramConstraint constraint =
      Robust(Expression("x1 + xi1 + 0.1*xi1^2 - 1", 1, 1), ThreeScenarios(), RobustMethodKind::kKernel, 0.1, {0});
  const KernelBasis& basis = *constraint.robust->kernel_basis();
  const int support = static_cast<int>(basis.support_points.rows());
  const ConstraintBlocks laid_out = LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 0, 1);
  // f0 at 1, beta at 2..4, tau at 5.
  ASSERT_EQ(laid_out.auxiliaries.size(), 3u);
  EXPECT_EQ(laid_out.auxiliaries[0].first, 1);
  EXPECT_EQ(laid_out.auxiliaries[1].first, 2);
  EXPECT_EQ(laid_out.auxiliaries[1].count, 3);
  EXPECT_EQ(laid_out.auxiliaries[2].first, 5);
  EXPECT_EQ(laid_out.auxiliaries[2].lower, 0);
  EXPECT_EQ(laid_out.num_auxiliaries(), 5);
  ASSERT_EQ(laid_out.blocks.size(), 3u);
  EXPECT_EQ(laid_out.blocks[0].function, RowBlock::Function::kNone);
  EXPECT_EQ(laid_out.blocks[0].linear_variables, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(laid_out.blocks[0].num_rows(), 3);
  EXPECT_EQ(laid_out.blocks[1].function, RowBlock::Function::kValue);
  EXPECT_EQ(laid_out.blocks[1].num_rows(), support);
  EXPECT_EQ(laid_out.blocks[1].linear_variables, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(laid_out.blocks[2].function, RowBlock::Function::kNorm);
  EXPECT_EQ(laid_out.blocks[2].variables, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(laid_out.blocks[2].linear_variables, (std::vector<int>{5}));
  ExpectConsecutiveRows(laid_out, 0);
  EXPECT_EQ(laid_out.num_rows(), 3 + support + 1);
}

TEST(LayOutConstraint, IsAFunctionOfItsArgumentsAlone) {
  const ProgramConstraint constraint =
      Robust(Expression("x1 + xi1^2 - 1", 1, 1), ThreeScenarios(), RobustMethodKind::kGradient, 0.5, {0});
  const ConstraintBlocks first = LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 2, 4);
  const ConstraintBlocks again = LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 2, 4);
  ASSERT_EQ(first.blocks.size(), again.blocks.size());
  for (size_t k = 0; k < first.blocks.size(); ++k) {
    EXPECT_TRUE(SameStructure(first.blocks[k], again.blocks[k]));
    EXPECT_EQ(first.blocks[k].first_row, again.blocks[k].first_row);
    EXPECT_EQ(first.blocks[k].upper, again.blocks[k].upper);
  }
  EXPECT_EQ(first.auxiliaries[0].initial, again.auxiliaries[0].initial);
}

TEST(SameStructure, DataMayDifferShapesMayNot) {
  const ProgramConstraint three =
      Robust(Expression("x1 + xi1 - 1", 1, 1), ThreeScenarios(), RobustMethodKind::kScenario, 0, {0});
  const ProgramConstraint other_data = Robust(Expression("x1 + xi1 - 1", 1, 1),
                                              (Eigen::MatrixXd(3, 1) << 0.5, 0, 1).finished(),
                                              RobustMethodKind::kScenario, 0, {0});
  const ProgramConstraint two =
      Robust(Expression("x1 + xi1 - 1", 1, 1), Eigen::MatrixXd::Zero(2, 1), RobustMethodKind::kScenario, 0, {0});
  const ProgramConstraint other_variable =
      Robust(Expression("x1 + xi1 - 1", 1, 1), ThreeScenarios(), RobustMethodKind::kScenario, 0, {1});
  auto block = [](const ProgramConstraint& constraint) {
    return LayOutConstraint(constraint, Eigen::VectorXd::Zero(1), 0, 2).blocks.at(0);
  };
  EXPECT_TRUE(SameStructure(block(three), block(other_data)));
  EXPECT_FALSE(SameStructure(block(three), block(two)));
  EXPECT_FALSE(SameStructure(block(three), block(other_variable)));
  RowBlock gradient_norm = block(three);
  gradient_norm.function = RowBlock::Function::kGradientNorm;
  EXPECT_FALSE(SameStructure(block(three), gradient_norm));
}

}  // namespace
}  // namespace drc
