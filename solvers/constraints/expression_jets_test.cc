#include "solvers/constraints/expression_jets_internal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "solvers/constraints/expression.h"
#include "solvers/constraints/expression_compiler_internal.h"

namespace drc::internal {
namespace {

ExpressionProgram MustCompileProgram(const std::string& text, int num_x, int num_xi) {
  StatusOr<ExpressionProgram> program = CompileExpressionProgram(text, num_x, num_xi, ExpressionLimits{});
  EXPECT_TRUE(program.ok()) << text << ": " << program.status().ToString();
  if (!program.ok()) return CompileExpressionProgram("0", 0, 0, ExpressionLimits{}).value();
  return std::move(program).value();
}

// f = x1^2 x2 + sin(x2) xi1: gradient (2 x1 x2, x1^2 + cos(x2) xi1),
// Hessian [[2 x2, 2 x1], [2 x1, -sin(x2) xi1]], whatever the x size (the
// fixed-size code for n <= 4, the run-time-sized one beyond).
TEST(EvaluateJets, HandComputedGradientAndHessianAtEverySize) {
  for (int n : {2, 3, 4, 5, 9}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const ExpressionProgram program = MustCompileProgram("x1^2 * x2 + sin(x2) * xi1", n, 1);
    Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(n, 0.5, 2.0);
    const double x1 = x[0], x2 = x[1], xi1 = -0.7;
    const Eigen::VectorXd xi = Eigen::VectorXd::Constant(1, xi1);
    Eigen::VectorXd gradient(n);
    Eigen::MatrixXd hessian(n, n);
    const double value = EvaluateJets<true>(program, x, xi, gradient.data(), hessian.data());
    EXPECT_DOUBLE_EQ(value, x1 * x1 * x2 + std::sin(x2) * xi1);
    Eigen::VectorXd expected_gradient = Eigen::VectorXd::Zero(n);
    expected_gradient << 2 * x1 * x2, x1 * x1 + std::cos(x2) * xi1, Eigen::VectorXd::Zero(n - 2);
    Eigen::MatrixXd expected_hessian = Eigen::MatrixXd::Zero(n, n);
    expected_hessian.topLeftCorner(2, 2) << 2 * x2, 2 * x1, 2 * x1, -std::sin(x2) * xi1;
    EXPECT_TRUE(gradient.isApprox(expected_gradient, 1e-14)) << gradient.transpose();
    EXPECT_TRUE(hessian.isApprox(expected_hessian, 1e-14)) << hessian;
    EXPECT_EQ(hessian, hessian.transpose());

    Eigen::VectorXd first_order(n);
    EXPECT_EQ(EvaluateJets<false>(program, x, xi, first_order.data(), nullptr), value);
    EXPECT_EQ(first_order, gradient);
  }
}

TEST(EvaluateJets, ConstantResultsAndConstantOperands) {
  const Eigen::Vector2d x(0.3, -1.2);
  Eigen::Vector2d gradient;
  Eigen::Matrix2d hessian;
  // max picks the constant: no derivatives at all.
  const ExpressionProgram picks_constant = MustCompileProgram("max(x1, 5)", 2, 0);
  EXPECT_EQ(EvaluateJets<true>(picks_constant, x, Eigen::VectorXd(), gradient.data(), hessian.data()), 5);
  EXPECT_EQ(gradient, Eigen::Vector2d::Zero());
  EXPECT_EQ(hessian, Eigen::Matrix2d::Zero());
  // A constant divided by x2: d/dx2 (3 / x2) = -3 / x2^2, second 6 / x2^3.
  const ExpressionProgram quotient = MustCompileProgram("3 / x2", 2, 0);
  const double value = EvaluateJets<true>(quotient, x, Eigen::VectorXd(), gradient.data(), hessian.data());
  EXPECT_DOUBLE_EQ(value, 3 / x[1]);
  EXPECT_EQ(gradient[0], 0);
  EXPECT_DOUBLE_EQ(gradient[1], -3 / (x[1] * x[1]));
  EXPECT_DOUBLE_EQ(hessian(1, 1), 6 / (x[1] * x[1] * x[1]));
  EXPECT_EQ(hessian(0, 0), 0);
  EXPECT_EQ(hessian(0, 1), 0);
}

TEST(EvaluateJets, DeepProgramsUseTheHeap) {
  // 300 nested sums need 301 stack slots of 1 + n + n(n+1)/2 doubles, beyond
  // the inline buffer.
  std::string text;
  for (int i = 0; i < 300; ++i) text += "x1 * x2 + (";
  text += "x1";
  for (int i = 0; i < 300; ++i) text += ")";
  StatusOr<ExpressionProgram> program =
      CompileExpressionProgram(text, 2, 0, ExpressionLimits{.max_length = 100000, .max_depth = 1000, .max_nodes = 100000});
  ASSERT_TRUE(program.ok()) << program.status().ToString();
  ASSERT_GT(program->max_stack, 256);
  const Eigen::Vector2d x(2, 3);
  Eigen::Vector2d gradient;
  Eigen::Matrix2d hessian;
  EXPECT_DOUBLE_EQ(EvaluateJets<true>(*program, x, Eigen::VectorXd(), gradient.data(), hessian.data()), 300 * 6 + 2);
  EXPECT_DOUBLE_EQ(gradient[0], 300 * 3 + 1);
  EXPECT_DOUBLE_EQ(gradient[1], 300 * 2);
  EXPECT_DOUBLE_EQ(hessian(0, 1), 300);
  EXPECT_EQ(hessian(0, 0), 0);
}

}  // namespace
}  // namespace drc::internal
