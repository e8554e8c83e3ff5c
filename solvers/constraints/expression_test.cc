#include "solvers/constraints/expression.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "solvers/constraints/expression_test_helpers.h"

namespace drc {
namespace {

using namespace expression_testing;

TEST(CompiledExpression, HandComputedValues) {
  EXPECT_DOUBLE_EQ(EvaluateText("abs(x2 + xi2) - 3", Eigen::Vector2d(0.5, -2), Eigen::Vector2d(1, 0.5)), -1.5);
  EXPECT_DOUBLE_EQ(EvaluateText("abs(x2 + xi2) - 3", Eigen::Vector2d(0.5, 2), Eigen::Vector2d(1, 4)), 3);
  EXPECT_DOUBLE_EQ(
      EvaluateText("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", Eigen::Vector2d(1, 2), Eigen::Vector2d(3, -1)),
      std::exp(0.4) - 6);
}

TEST(CompiledExpression, EveryFunctionMatchesStd) {
  const struct {
    const char* name;
    double (*reference)(double);
    double low, high;
  } unary[] = {
      {"exp", [](double v) { return std::exp(v); }, -3, 3},
      {"log", [](double v) { return std::log(v); }, 0.01, 5},
      {"sqrt", [](double v) { return std::sqrt(v); }, 0, 5},
      {"abs", [](double v) { return std::abs(v); }, -3, 3},
      {"sin", [](double v) { return std::sin(v); }, -4, 4},
      {"cos", [](double v) { return std::cos(v); }, -4, 4},
      {"tan", [](double v) { return std::tan(v); }, -1.5, 1.5},
      {"tanh", [](double v) { return std::tanh(v); }, -3, 3},
      {"sinh", [](double v) { return std::sinh(v); }, -3, 3},
      {"cosh", [](double v) { return std::cosh(v); }, -3, 3},
      {"atan", [](double v) { return std::atan(v); }, -5, 5},
  };
  std::mt19937 random(7);
  for (const auto& f : unary) {
    const CompiledExpression expression = MustCompile(std::string(f.name) + "(x1)", 1, 0);
    std::uniform_real_distribution<double> point(f.low, f.high);
    for (int trial = 0; trial < 20; ++trial) {
      const double v = point(random);
      EXPECT_EQ(expression.Evaluate(AsVector(v), Eigen::VectorXd()), f.reference(v)) << f.name << " at " << v;
      const AutoDiff differentiated = expression.Evaluate(Single(AutoDiff(v, Eigen::VectorXd::Ones(1))),
                                     VectorX<AutoDiff>());
      EXPECT_EQ(differentiated.value(), f.reference(v)) << f.name << " at " << v;
    }
  }
  const CompiledExpression pow_function = MustCompile("pow(x1, x2)", 2, 0);
  const CompiledExpression pow_operator = MustCompile("x1 ^ x2", 2, 0);
  const CompiledExpression minimum = MustCompile("min(x1, x2)", 2, 0);
  const CompiledExpression maximum = MustCompile("max(x1, x2)", 2, 0);
  const CompiledExpression quotient = MustCompile("x1 / x2", 2, 0);
  std::uniform_real_distribution<double> point(-3, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d x(std::abs(point(random)) + 0.01, point(random));
    EXPECT_EQ(pow_function.Evaluate<double>(x, Eigen::VectorXd()), std::pow(x[0], x[1]));
    EXPECT_EQ(pow_operator.Evaluate<double>(x, Eigen::VectorXd()), std::pow(x[0], x[1]));
    const Eigen::Vector2d y(point(random), point(random));
    EXPECT_EQ(minimum.Evaluate<double>(y, Eigen::VectorXd()), std::min(y[0], y[1]));
    EXPECT_EQ(maximum.Evaluate<double>(y, Eigen::VectorXd()), std::max(y[0], y[1]));
    EXPECT_EQ(quotient.Evaluate<double>(y, Eigen::VectorXd()), y[0] / y[1]);
  }
  // A constant integer exponent goes through std::pow, which is exact for
  // negative bases.
  EXPECT_EQ(EvaluateText("x1^3", AsVector(-1.7), Eigen::VectorXd()), std::pow(-1.7, 3));
  EXPECT_EQ(EvaluateText("x1^-2", AsVector(-1.7), Eigen::VectorXd()), std::pow(-1.7, -2));
}

TEST(CompiledExpression, MinAndMaxPropagateNan) {
  const Eigen::Vector2d x(std::nan(""), 1);
  EXPECT_TRUE(std::isnan(EvaluateText("min(x1, x2)", x, Eigen::VectorXd())));
  EXPECT_TRUE(std::isnan(EvaluateText("max(x2, x1)", x, Eigen::VectorXd())));
}

TEST(CompiledExpression, DeepStackFallsBackToTheHeap) {
  // Right-nested sums need one stack slot per level: beyond the inline
  // buffer of the double path.
  const int levels = 400;
  const std::string text = Repeat("x1 + (", levels) + "x1" + Repeat(")", levels);
  const ExpressionLimits limits{.max_length = 100000, .max_depth = 1000, .max_nodes = 100000};
  const CompiledExpression expression = MustCompile(text, 1, 0, limits);
  EXPECT_DOUBLE_EQ(expression.Evaluate<double>(AsVector(0.5), Eigen::VectorXd()), 0.5 * (levels + 1));
  const AutoDiff differentiated = expression.Evaluate(Single(Seed1(0.5)), VectorX<AutoDiff>());
  EXPECT_DOUBLE_EQ(differentiated.derivatives()[0], levels + 1);
}

}  // namespace
}  // namespace drc
