#include "solvers/constraints/expression_dual_internal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "solvers/constraints/expression.h"
#include "solvers/constraints/expression_test_helpers.h"

namespace drc {
namespace {

using namespace expression_testing;

struct OneVariableCase {
  const char* text;
  double low, high;
};

// Every function and operator, in one variable, up to the third derivative.
const OneVariableCase kOneVariableCases[] = {
    {"exp(x1)", -2, 2},       {"log(x1)", 0.2, 3},          {"sqrt(x1)", 0.2, 3},
    {"abs(x1)", 0.1, 2},      {"abs(x1)", -2, -0.1},        {"sin(x1)", -3, 3},
    {"cos(x1)", -3, 3},       {"tan(x1)", -1.2, 1.2},       {"tanh(x1)", -2, 2},
    {"sinh(x1)", -2, 2},      {"cosh(x1)", -2, 2},          {"atan(x1)", -3, 3},
    {"pow(x1, 2.5)", 0.2, 3}, {"x1^3", -2, -0.1},           {"x1^-2", -2, -0.2},
    {"x1^2", 0, 0},           {"x1^0 * 3", -2, 2},          {"pow(1.5, x1)", -2, 2},
    {"pow(x1, x1)", 0.2, 2},  {"x1 ^ (0.5 * x1)", 0.2, 2},  {"min(x1, 0.3 * x1 + 0.5)", -2, 0.6},
    {"min(x1, 0.3 * x1 + 0.5)", 0.8, 2}, {"max(x1^2, 0.5)", 0.8, 2}, {"max(x1^2, 0.5)", -0.6, 0.6},
    {"1 / x1", 0.2, 2},       {"(x1 + 2) / (x1^2 + 1)", -2, 2}, {"-x1 * x1 - x1 + 3", -2, 2},
};

TEST(CompiledExpression, ThirdOrderAutoDiffOfEveryFunction) {
  std::mt19937 random(11);
  const double step = 1e-4;
  for (const OneVariableCase& c : kOneVariableCases) {
    const CompiledExpression expression = MustCompile(c.text, 1, 0);
    std::uniform_real_distribution<double> point(c.low, c.high);
    for (int trial = 0; trial < 5; ++trial) {
      const double v = point(random);
      const auto first = [&](double at) {
        return expression.Evaluate(Single(Seed1(at)), VectorX<AutoDiff>()).derivatives()[0];
      };
      const auto second = [&](double at) {
        return expression.Evaluate(Single(Seed2(at)), VectorX<AutoDiff2>())
            .derivatives()[0]
            .derivatives()[0];
      };
      const AutoDiff3 r = expression.Evaluate(Single(Seed3(v)), VectorX<AutoDiff3>());
      const double value = expression.Evaluate(AsVector(v), Eigen::VectorXd());
      ASSERT_EQ(r.derivatives().size(), 1) << c.text;
      ASSERT_EQ(r.derivatives()[0].derivatives().size(), 1) << c.text;
      ASSERT_EQ(r.derivatives()[0].derivatives()[0].derivatives().size(), 1) << c.text;
      const double third = r.derivatives()[0].derivatives()[0].derivatives()[0];
      // The lower orders agree exactly across levels.
      EXPECT_EQ(r.value().value().value(), value) << c.text;
      EXPECT_EQ(r.value().value().derivatives()[0], first(v)) << c.text;
      EXPECT_EQ(r.derivatives()[0].value().value(), first(v)) << c.text;
      EXPECT_EQ(r.derivatives()[0].derivatives()[0].value(), second(v)) << c.text;
      EXPECT_EQ(r.value().derivatives()[0].derivatives()[0], second(v)) << c.text;
      // Each order matches the central difference of the one below.
      const auto f = [&](double at) { return expression.Evaluate(AsVector(at), Eigen::VectorXd()); };
      const double tolerance = 1e-5;
      EXPECT_NEAR(first(v), (f(v + step) - f(v - step)) / (2 * step), tolerance * (1 + std::abs(first(v))))
          << c.text << " at " << v;
      EXPECT_NEAR(second(v), (first(v + step) - first(v - step)) / (2 * step),
                  tolerance * (1 + std::abs(second(v))))
          << c.text << " at " << v;
      EXPECT_NEAR(third, (second(v + step) - second(v - step)) / (2 * step), tolerance * (1 + std::abs(third)))
          << c.text << " at " << v;
    }
  }
  // Known closed forms where the finite difference could hide a sign slip.
  const auto third_at = [](const char* text, double v) {
    return MustCompile(text, 1, 0)
        .Evaluate(Single(Seed3(v)), VectorX<AutoDiff3>())
        .derivatives()[0]
        .derivatives()[0]
        .derivatives()[0];
  };
  EXPECT_DOUBLE_EQ(third_at("x1^3", -1.3), 6);
  EXPECT_DOUBLE_EQ(third_at("x1^2", 0), 0);  // not NaN from 0 * 0^-1
  EXPECT_DOUBLE_EQ(third_at("sin(x1)", 0.4), -std::cos(0.4));
  EXPECT_DOUBLE_EQ(third_at("exp(2 * x1)", 0.3), 8 * std::exp(0.6));
  EXPECT_DOUBLE_EQ(third_at("atan(x1)", 0), -2);
}

TEST(CompiledExpression, EmptyDerivativesCountAsZero) {
  // xi given as plain constants (empty derivative vectors at every level)
  // must give the same x-derivatives as xi seeded with explicit zeros.
  const CompiledExpression expression = MustCompile("x1 * xi1 + exp(xi1) / x1 - min(xi1, x1) ^ 2 + pow(xi1, x1)", 1, 1);
  const double x = 0.7, xi = 1.3;
  const VectorX<AutoDiff3> seeded_x = Single(Seed3(x));
  const AutoDiff3 with_empty = expression.Evaluate(seeded_x, Single(Constant<AutoDiff3>(xi)));
  const AutoDiff2 zero2(AutoDiff(0, Eigen::VectorXd::Zero(1)),
                        Single(AutoDiff(0, Eigen::VectorXd::Zero(1))));
  const AutoDiff3 xi_zeros(AutoDiff2(AutoDiff(xi, Eigen::VectorXd::Zero(1)),
                                     Single(AutoDiff(0, Eigen::VectorXd::Zero(1)))),
                           Single(zero2));
  const AutoDiff3 with_zeros = expression.Evaluate(seeded_x, Single(xi_zeros));
  EXPECT_EQ(with_empty.value().value().value(), with_zeros.value().value().value());
  EXPECT_DOUBLE_EQ(with_empty.derivatives()[0].derivatives()[0].derivatives()[0],
                   with_zeros.derivatives()[0].derivatives()[0].derivatives()[0]);
  EXPECT_DOUBLE_EQ(with_empty.value().derivatives()[0].derivatives()[0],
                   with_zeros.value().derivatives()[0].derivatives()[0]);
  // A formula that ignores its inputs still has derivatives shaped like
  // the seeds, all zero.
  for (const char* text : {"2 * pi", "max(x1, 5)"}) {
    const AutoDiff3 constant = MustCompile(text, 1, 1).Evaluate(seeded_x, VectorX<AutoDiff3>());
    EXPECT_GE(ValueOf(constant), 5) << text;
    ASSERT_EQ(constant.derivatives().size(), 1) << text;
    ASSERT_EQ(constant.value().derivatives().size(), 1) << text;
    ASSERT_EQ(constant.value().value().derivatives().size(), 1) << text;
    ASSERT_EQ(constant.derivatives()[0].derivatives().size(), 1) << text;
    ASSERT_EQ(constant.derivatives()[0].derivatives()[0].derivatives().size(), 1) << text;
    EXPECT_EQ(constant.derivatives()[0].derivatives()[0].derivatives()[0], 0) << text;
  }
}

// The arithmetic itself, without the compiler.
TEST(DualArithmetic, EmptyDerivativesAreZerosOfAnySize) {
  const AutoDiff seeded(3, Eigen::Vector2d(1, 2));
  const AutoDiff constant(5, Eigen::VectorXd());
  const AutoDiff sum = internal::Add(seeded, constant);
  EXPECT_EQ(sum.value(), 8);
  EXPECT_EQ(sum.derivatives(), Eigen::Vector2d(1, 2));
  const AutoDiff difference = internal::Subtract(constant, seeded);
  EXPECT_EQ(difference.value(), 2);
  EXPECT_EQ(difference.derivatives(), Eigen::Vector2d(-1, -2));
  const AutoDiff product = internal::Multiply(constant, seeded);
  EXPECT_EQ(product.value(), 15);
  EXPECT_EQ(product.derivatives(), Eigen::Vector2d(5, 10));
  // Two constants stay a constant: no derivative vector appears.
  EXPECT_EQ(internal::Multiply(constant, constant).derivatives().size(), 0);
  // Vectors of different lengths combine entrywise, the shorter padded.
  const AutoDiff longer(1, Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(internal::Add(seeded, longer).derivatives(), Eigen::Vector3d(2, 3, 1));
}

TEST(DualArithmetic, ChainRuleByHand) {
  const AutoDiff a(0.5, Eigen::VectorXd::Ones(1));
  const AutoDiff b(2, Eigen::VectorXd::Constant(1, 3));
  EXPECT_DOUBLE_EQ(internal::Divide(a, b).derivatives()[0], (1 * 2 - 0.5 * 3) / 4.0);
  EXPECT_EQ(internal::Divide(a, b).value(), 0.25);
  EXPECT_DOUBLE_EQ(internal::Tan(a).derivatives()[0], 1 + std::tan(0.5) * std::tan(0.5));
  EXPECT_DOUBLE_EQ(internal::Tanh(a).derivatives()[0], 1 - std::tanh(0.5) * std::tanh(0.5));
  EXPECT_DOUBLE_EQ(internal::Atan(a).derivatives()[0], 1 / 1.25);
  EXPECT_DOUBLE_EQ(internal::Sqrt(b).derivatives()[0], 3 * 0.5 / std::sqrt(2.0));
  // d/db a^b = log(a) a^b; d/da = b a^(b - 1).
  const AutoDiff power = internal::Pow(a, b);
  EXPECT_EQ(power.value(), std::pow(0.5, 2.0));
  EXPECT_DOUBLE_EQ(power.derivatives()[0], 2 * 0.5 + 3 * std::log(0.5) * 0.25);
  EXPECT_EQ(internal::Abs(AutoDiff(-2, Eigen::VectorXd::Ones(1))).derivatives()[0], -1);
  EXPECT_EQ(internal::Abs(AutoDiff(0, Eigen::VectorXd::Ones(1))).derivatives()[0], 1);
}

TEST(DualArithmetic, PowConstantZeroHasAnExactZeroSlope) {
  // x^0 at x = 0: the slope is 0, not 0 * 0^-1 = NaN, at every order.
  const AutoDiff2 zero = Seed2(0);
  const AutoDiff2 power = internal::PowConstant(zero, 0.0);
  EXPECT_EQ(power.value().value(), 1);
  EXPECT_EQ(power.derivatives()[0].value(), 0);
  EXPECT_EQ(power.derivatives()[0].derivatives()[0], 0);
  // (-2)^3 through std::pow with an integer exponent, slope 3 (-2)^2.
  const AutoDiff cube = internal::PowConstant(AutoDiff(-2, Eigen::VectorXd::Ones(1)), 3.0);
  EXPECT_EQ(cube.value(), -8);
  EXPECT_EQ(cube.derivatives()[0], 12);
}

TEST(DualArithmetic, MinMaxAndPadding) {
  const double nan = std::nan("");
  EXPECT_TRUE(std::isnan(internal::Min(nan, 1.0)));
  EXPECT_TRUE(std::isnan(internal::Max(1.0, nan)));
  const AutoDiff first(1, Eigen::VectorXd::Constant(1, 10));
  const AutoDiff second(1, Eigen::VectorXd::Constant(1, 20));
  EXPECT_EQ(internal::Min(first, second).derivatives()[0], 10);  // the first wins a tie
  EXPECT_EQ(internal::Max(first, second).derivatives()[0], 10);
  AutoDiff2 constant = Constant<AutoDiff2>(4);
  internal::PadLike(constant, Seed2(1));
  ASSERT_EQ(constant.derivatives().size(), 1);
  EXPECT_EQ(constant.derivatives()[0].value(), 0);
  ASSERT_EQ(constant.derivatives()[0].derivatives().size(), 1);
  EXPECT_EQ(constant.value().derivatives().size(), 1);
}

}  // namespace
}  // namespace drc
