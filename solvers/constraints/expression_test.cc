#include "solvers/constraints/expression.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/expression_constraint.h"

namespace drc {
namespace {

CompiledExpression MustCompile(const std::string& text, int num_x, int num_xi,
                               const ExpressionLimits& limits = {}) {
  StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(text, num_x, num_xi, limits);
  EXPECT_TRUE(compiled.ok()) << text << ": " << compiled.status().ToString();
  if (!compiled.ok()) return CompiledExpression::Compile("0", 0, 0).value();
  return std::move(compiled).value();
}

std::unique_ptr<ExpressionConstraint> MustCreate(const std::string& text, int num_decision, int num_uncertain) {
  auto created = ExpressionConstraint::Create(text, num_decision, num_uncertain);
  EXPECT_TRUE(created.ok()) << text << ": " << created.status().ToString();
  if (!created.ok()) return std::move(ExpressionConstraint::Create("0", 1, 0)).value();
  return std::move(created).value();
}

double EvaluateText(const std::string& text, const Eigen::VectorXd& x, const Eigen::VectorXd& xi) {
  return MustCompile(text, static_cast<int>(x.size()), static_cast<int>(xi.size())).Evaluate(x, xi);
}

// Central differences of a vector function; its Jacobian is rows x at.size().
Eigen::MatrixXd FiniteDifferenceJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                         const Eigen::VectorXd& at, double step) {
  const Eigen::Index rows = f(at).size();
  Eigen::MatrixXd jacobian(rows, at.size());
  for (Eigen::Index i = 0; i < at.size(); ++i) {
    Eigen::VectorXd plus = at, minus = at;
    plus[i] += step;
    minus[i] -= step;
    jacobian.col(i) = (f(plus) - f(minus)) / (2 * step);
  }
  return jacobian;
}

Eigen::VectorXd AsVector(double v) { return Eigen::VectorXd::Constant(1, v); }

// A one-entry vector of any scalar (Constant() would give an expression that
// does not deduce Evaluate's scalar type).
template <typename T>
VectorX<T> Single(const T& v) {
  VectorX<T> out(1);
  out[0] = v;
  return out;
}

void ExpectClose(const Eigen::MatrixXd& exact, const Eigen::MatrixXd& approximate, double tolerance,
                 const std::string& what) {
  ASSERT_EQ(exact.rows(), approximate.rows()) << what;
  ASSERT_EQ(exact.cols(), approximate.cols()) << what;
  for (Eigen::Index i = 0; i < exact.rows(); ++i) {
    for (Eigen::Index j = 0; j < exact.cols(); ++j) {
      EXPECT_NEAR(exact(i, j), approximate(i, j), tolerance * (1 + std::abs(exact(i, j))))
          << what << " (" << i << ", " << j << ")";
    }
  }
}

TEST(CompiledExpression, HandComputedValues) {
  EXPECT_DOUBLE_EQ(EvaluateText("abs(x2 + xi2) - 3", Eigen::Vector2d(0.5, -2), Eigen::Vector2d(1, 0.5)), -1.5);
  EXPECT_DOUBLE_EQ(EvaluateText("abs(x2 + xi2) - 3", Eigen::Vector2d(0.5, 2), Eigen::Vector2d(1, 4)), 3);
  EXPECT_DOUBLE_EQ(
      EvaluateText("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", Eigen::Vector2d(1, 2), Eigen::Vector2d(3, -1)),
      std::exp(0.4) - 6);
}

TEST(CompiledExpression, PrecedenceAssociativityAndLiterals) {
  const Eigen::Vector2d x(3, -2);
  const Eigen::VectorXd xi = AsVector(0.5);
  const struct {
    const char* text;
    double expected;
  } cases[] = {
      {"1 - 2 - 3", -4},
      {"8 / 4 / 2", 1},
      {"2 * 3 + 4 * 5", 26},
      {"2 + 3 * 4", 14},
      {"(2 + 3) * 4", 20},
      {"2 ^ 3 ^ 2", 512},
      {"(2 ^ 3) ^ 2", 64},
      {"-2 ^ 2", -4},
      {"-x1^2", -9},
      {"(-x1)^2", 9},
      {"x2^2", 4},
      {"x2^3", -8},
      {"x2^-1", -0.5},
      {"2^-1", 0.5},
      {"-2^-2", -0.25},
      {"2^x1", 8},
      {"pow(x2, 2)", 4},
      {"pow(x2, 1 + 2)", -8},
      {"-x1 * -x2", -6},
      {"--x1", 3},
      {"+x1", 3},
      {"-+-x1", 3},
      {"2 * -3", -6},
      {"x1 - -x2", 1},
      {"x1 / x2 * xi1", -0.75},
      {"x1 - x2 * xi1 ^ 2", 3.5},
      {"2 * x1 ^ 2 / 3", 6},
      {"min(x1, x2) + 10 * max(x1, x2)", 28},
      {"1e-3 + .5 + 2.5E+4 + 1. + 3", 25004.501},
      {"1E2 + 2e+1 + 5e-1", 120.5},
      {"1e-999", 0},
      {"pi", std::numbers::pi},
      {" \t x1\n*\r2 ", 6},
      {"xi1 * 2^2", 2},
      {"sqrt(abs(x2) * 8)", 4},
  };
  for (const auto& c : cases) {
    EXPECT_DOUBLE_EQ(EvaluateText(c.text, x, xi), c.expected) << c.text;
  }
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

// One variable seeded at every level, so that derivatives()[0] chains give
// f', f'' and f'''.
AutoDiff Seed1(double v) { return AutoDiff(v, Eigen::VectorXd::Ones(1)); }
AutoDiff2 Seed2(double v) {
  return AutoDiff2(Seed1(v), Single(AutoDiff(1, Eigen::VectorXd::Zero(1))));
}
AutoDiff3 Seed3(double v) {
  const AutoDiff2 one(AutoDiff(1, Eigen::VectorXd::Zero(1)),
                      Single(AutoDiff(0, Eigen::VectorXd::Zero(1))));
  return AutoDiff3(Seed2(v), Single(one));
}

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

struct DerivativeCase {
  const char* text;
  // Distance from a kink of abs/min/max, which finite differences must not
  // straddle; nullptr when smooth.
  double (*kink)(const Eigen::VectorXd& x, const Eigen::VectorXd& xi);
};

// n = m = 2, each function and operator coupled between x and xi, defined on
// all of [-1, 1]^4.
const DerivativeCase kDerivativeCases[] = {
    {"abs(x2 + xi2) - 3", [](const Eigen::VectorXd& x, const Eigen::VectorXd& xi) { return std::abs(x[1] + xi[1]); }},
    {"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", nullptr},
    {"exp(0.5*x1*xi1 - x2 + 0.3*xi2^2)", nullptr},
    {"log(0.5 + x1^2 + x2^2*xi1^2 + xi2^2)", nullptr},
    {"sqrt(0.5 + x1^2*xi1^2 + x2^2 + (xi2*x1)^2)", nullptr},
    {"abs(x1*xi1 - x2*xi2 + 0.3)",
     [](const Eigen::VectorXd& x, const Eigen::VectorXd& xi) { return std::abs(x[0] * xi[0] - x[1] * xi[1] + 0.3); }},
    {"sin(x1*xi1 + x2^2*xi2)", nullptr},
    {"cos(2*x1*xi2 - x2*xi1)", nullptr},
    {"tan(0.4*(x1*xi1 + x2*xi2))", nullptr},
    {"tanh(x1*xi1 - x2*xi2^2 + 0.2*x1^2)", nullptr},
    {"sinh(x1*xi1 + 0.5*x2*xi2)", nullptr},
    {"cosh(x1*xi1 - 0.5*x2*xi2 + 0.1)", nullptr},
    {"atan(2*x1*xi1 + x2*xi2^2)", nullptr},
    {"pow(1 + x1^2 + xi1^2, 0.5*x2 - xi2*x1)", nullptr},
    {"(2 + x1)^(x2*xi1)", nullptr},
    {"(x1*xi1 - x2 + xi2)^3", nullptr},
    {"(2 + x1*xi1 + 0.5*x2)^-2", nullptr},
    {"(1 + x1^2*xi1^2 + x2^2)^0.7", nullptr},
    {"(x1 - xi1)^2 * (x2 + xi2)^2", nullptr},
    {"min(x1*xi1, x2^2*xi2 + 0.1)",
     [](const Eigen::VectorXd& x, const Eigen::VectorXd& xi) {
       return std::abs(x[0] * xi[0] - x[1] * x[1] * xi[1] - 0.1);
     }},
    {"max(x1*xi1 + xi2, sin(x2)*xi1)",
     [](const Eigen::VectorXd& x, const Eigen::VectorXd& xi) {
       return std::abs(x[0] * xi[0] + xi[1] - std::sin(x[1]) * xi[0]);
     }},
    {"(x1*xi1 + 1)/(2 + x2^2 + xi2^2*x1^2) - x1/(3 + xi1)", nullptr},
    {"-x1^2*xi1 - (x2 - xi2)^2 + 2^(x1*xi2)", nullptr},
    {"pi*x1*xi1^2 + x2^0*xi2 + 0*x2", nullptr},
};

TEST(ExpressionConstraint, DerivativesMatchFiniteDifferencesAtEveryOrder) {
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(-1, 1);
  const double step = 1e-5, tolerance = 1e-6;
  for (const DerivativeCase& c : kDerivativeCases) {
    SCOPED_TRACE(c.text);
    const std::unique_ptr<ExpressionConstraint> constraint = MustCreate(c.text, 2, 2);
    for (int trial = 0; trial < 6; ++trial) {
      Eigen::VectorXd x(2), xi(2);
      do {
        x << unit(random), unit(random);
        xi << unit(random), unit(random);
      } while (c.kink != nullptr && c.kink(x, xi) < 0.05);
      SCOPED_TRACE("x = (" + std::to_string(x[0]) + ", " + std::to_string(x[1]) + "), xi = (" +
                   std::to_string(xi[0]) + ", " + std::to_string(xi[1]) + ")");

      // First order, in x and xi.
      const ConstraintGradients gradients = EvalGradients(*constraint, x, xi);
      EXPECT_EQ(gradients.value, constraint->Eval(x, xi));
      ExpectClose(gradients.grad_x.transpose(),
                  FiniteDifferenceJacobian([&](const Eigen::VectorXd& at) { return AsVector(constraint->Eval(at, xi)); },
                                           x, step),
                  tolerance, "grad_x");
      ExpectClose(gradients.grad_xi.transpose(),
                  FiniteDifferenceJacobian([&](const Eigen::VectorXd& at) { return AsVector(constraint->Eval(x, at)); },
                                           xi, step),
                  tolerance, "grad_xi");

      // Second order in x.
      const ConstraintHessianInX hessian = EvalHessianInX(*constraint, x, xi);
      EXPECT_EQ(hessian.value, gradients.value);
      ExpectClose(hessian.grad_x, gradients.grad_x, 1e-14, "grad_x of EvalHessianInX");
      ExpectClose(hessian.hess_x,
                  FiniteDifferenceJacobian(
                      [&](const Eigen::VectorXd& at) { return EvalGradients(*constraint, at, xi).grad_x; }, x, step),
                  tolerance, "hess_x");

      // ||grad_xi C|| and its x-derivatives (third order of C).
      const GradientNormInX norm = EvalGradientNorm(*constraint, x, xi, true);
      const GradientNormInX norm_first = EvalGradientNorm(*constraint, x, xi, false);
      ASSERT_GT(norm.norm, 1e-3);
      EXPECT_NEAR(norm.norm, gradients.grad_xi.norm(), 1e-14);
      ExpectClose(norm.grad_xi, gradients.grad_xi, 1e-14, "grad_xi of EvalGradientNorm");
      ExpectClose(norm_first.mixed, norm.mixed, 1e-12, "mixed, two levels vs three");
      ExpectClose(norm_first.grad_x, norm.grad_x, 1e-12, "norm grad_x, two levels vs three");
      ExpectClose(norm.mixed,
                  FiniteDifferenceJacobian(
                      [&](const Eigen::VectorXd& at) { return EvalGradients(*constraint, at, xi).grad_xi; }, x, step),
                  tolerance, "mixed");
      ExpectClose(norm.grad_x.transpose(),
                  FiniteDifferenceJacobian(
                      [&](const Eigen::VectorXd& at) { return AsVector(EvalGradients(*constraint, at, xi).grad_xi.norm()); },
                      x, step),
                  tolerance, "norm grad_x");
      ExpectClose(norm.hess_x,
                  FiniteDifferenceJacobian(
                      [&](const Eigen::VectorXd& at) { return EvalGradientNorm(*constraint, at, xi, false).grad_x; },
                      x, step),
                  tolerance, "norm hess_x");
    }
  }
}

TEST(CompiledExpression, RejectsBadExpressionsWithExactMessages) {
  const struct {
    std::string text;
    int num_x, num_xi;
    std::string message;
  } cases[] = {
      {"", 2, 1, "expression is empty"},
      {" \t\n ", 2, 1, "expression is empty"},
      {"x1 + ()", 2, 1, "position 7: unexpected token ')'"},
      {"y", 2, 1, "position 1: unknown name 'y'"},
      {"x1+x3", 2, 1, "position 4: index 3 of x is out of range (n = 2)"},
      {"x0", 2, 1, "position 1: index 0 of x is out of range (n = 2)"},
      {"2 * xi0", 2, 1, "position 5: index 0 of xi is out of range (m = 1)"},
      {"xi2", 2, 1, "position 1: index 2 of xi is out of range (m = 1)"},
      {"x1 + xi1", 2, 0, "position 6: index 1 of xi is out of range (m = 0)"},
      {"x99999999999", 2, 1, "position 1: index 99999999999 of x is out of range (n = 2)"},
      {"(x1 + x2", 2, 1, "position 9: expected ')' but found end of input"},
      {"(x1 + x2 x1)", 2, 1, "position 10: expected ')' but found 'x1'"},
      {"exp(x1, x2)", 2, 1, "position 1: function 'exp' takes 1 argument, got 2"},
      {"pow(x1)", 2, 1, "position 1: function 'pow' takes 2 arguments, got 1"},
      {"2 * sin()", 2, 1, "position 5: function 'sin' takes 1 argument, got 0"},
      {"max(x1, x2, 3)", 2, 1, "position 1: function 'max' takes 2 arguments, got 3"},
      {"exp + 1", 2, 1, "position 5: expected '(' after 'exp' but found '+'"},
      {"exp", 2, 1, "position 4: expected '(' after 'exp' but found end of input"},
      {"min(x1 x2)", 2, 1, "position 8: expected ',' or ')' but found 'x2'"},
      {"min(x1,", 2, 1, "position 8: unexpected end of input"},
      {"x1 +", 2, 1, "position 5: unexpected end of input"},
      {"x1 ^", 2, 1, "position 5: unexpected end of input"},
      {"-", 2, 1, "position 2: unexpected end of input"},
      {"x1 x2", 2, 1, "position 4: unexpected token 'x2'"},
      {"2x1", 2, 1, "position 2: unexpected token 'x1'"},
      {"x1)", 2, 1, "position 3: unexpected token ')'"},
      {"x1 , x2", 2, 1, "position 4: unexpected token ','"},
      {"* x1", 2, 1, "position 1: unexpected token '*'"},
      {"x1 ** 2", 2, 1, "position 5: unexpected token '*'"},
      {"pi(2)", 2, 1, "position 3: unexpected token '('"},
      {"x1(2)", 2, 1, "position 3: unexpected token '('"},
      {"1.5.2", 2, 1, "position 4: unexpected token '.2'"},
      {"x1 # 2", 2, 1, "position 4: unexpected character '#'"},
      {".", 2, 1, "position 1: unexpected character '.'"},
      {"x1 + \x01", 2, 1, "position 6: unexpected character '\\x01'"},
      {"x1 = 2", 2, 1, "position 4: unexpected character '='"},
      {"1e999", 2, 1, "position 1: number '1e999' is out of range"},
      {"-1e400 + x1", 2, 1, "position 2: number '1e400' is out of range"},
      {"0.0000001e316", 2, 1, "position 1: number '0.0000001e316' is out of range"},
      {"1e", 2, 1, "position 1: malformed number '1e'"},
      {"1e+ 2", 2, 1, "position 1: malformed number '1e+'"},
      {"x", 2, 1, "position 1: unknown name 'x'"},
      {"xi", 2, 1, "position 1: unknown name 'xi'"},
      {"x01", 2, 1, "position 1: unknown name 'x01'"},
      {"X1", 2, 1, "position 1: unknown name 'X1'"},
      {"e", 2, 1, "position 1: unknown name 'e'"},
      {"x1y", 2, 1, "position 1: unknown name 'x1y'"},
      {"ln(x1)", 2, 1, "position 1: unknown name 'ln'"},
      {"1 + " + std::string(40, 'a'), 2, 1,
       "position 5: unknown name '" + std::string(32, 'a') + "...'"},
  };
  for (const auto& c : cases) {
    const StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(c.text, c.num_x, c.num_xi);
    ASSERT_FALSE(compiled.ok()) << c.text;
    EXPECT_EQ(compiled.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_EQ(compiled.status().field(), "") << c.text;
    EXPECT_EQ(compiled.status().message(), c.message) << c.text;
  }
}

std::string Repeat(const std::string& piece, int times) {
  std::string out;
  for (int i = 0; i < times; ++i) out += piece;
  return out;
}

std::string MessageOf(const std::string& text, const ExpressionLimits& limits = {}) {
  const StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(text, 1, 0, limits);
  return compiled.ok() ? "ok" : compiled.status().message();
}

TEST(CompiledExpression, Limits) {
  const ExpressionLimits defaults;
  EXPECT_EQ(defaults.max_length, 4096);
  EXPECT_EQ(defaults.max_depth, 64);
  EXPECT_EQ(defaults.max_nodes, 2048);

  // Length counts bytes, whitespace included.
  EXPECT_EQ(MessageOf("x1" + std::string(4094, ' ')), "ok");
  EXPECT_EQ(MessageOf("x1" + std::string(4095, ' ')), "expression is longer than 4096 characters");
  EXPECT_EQ(MessageOf(std::string(5000, ' ')), "expression is longer than 4096 characters");
  EXPECT_EQ(MessageOf("x1 + 1", ExpressionLimits{.max_length = 5}), "expression is longer than 5 characters");

  // Depth: parentheses, calls, signs and exponents each add a level.
  EXPECT_EQ(MessageOf(Repeat("(", 64) + "x1" + Repeat(")", 64)), "ok");
  EXPECT_EQ(MessageOf(Repeat("(", 65) + "x1" + Repeat(")", 65)), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf(Repeat("exp(", 64) + "x1" + Repeat(")", 64)), "ok");
  EXPECT_EQ(MessageOf(Repeat("exp(", 65) + "x1" + Repeat(")", 65)), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf(Repeat("-", 64) + "x1"), "ok");
  EXPECT_EQ(MessageOf(Repeat("-", 65) + "x1"), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf("x1" + Repeat("^1", 64)), "ok");
  EXPECT_EQ(MessageOf("x1" + Repeat("^1", 65)), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf("((x1))", ExpressionLimits{.max_depth = 1}), "expression nests deeper than 1");
  // A long flat sum is not deep.
  EXPECT_EQ(MessageOf("x1" + Repeat("+x1", 1000)), "ok");

  // Nodes are counted before folding: 1023 sums of 1024 names, one sign.
  EXPECT_EQ(MessageOf("-x1" + Repeat("+x1", 1023)), "ok");
  EXPECT_EQ(MessageOf("-x1" + Repeat("+x1", 1024)), "expression has more than 2048 nodes");
  EXPECT_EQ(MessageOf("1" + Repeat("+1", 1024)), "expression has more than 2048 nodes");
  EXPECT_EQ(MessageOf("exp(x1) * 2", ExpressionLimits{.max_nodes = 3}), "expression has more than 3 nodes");
  EXPECT_EQ(MessageOf("exp(x1) * 2", ExpressionLimits{.max_nodes = 4}), "ok");
}

TEST(CompiledExpression, FoldsConstantsAndReportsIndices) {
  const CompiledExpression folded = MustCompile("x1 * (2 + 3) - exp(0) * 2^3", 1, 0);
  EXPECT_EQ(folded.num_nodes(), 5u);  // x1 5 * 8 -
  EXPECT_DOUBLE_EQ(folded.Evaluate<double>(AsVector(2), Eigen::VectorXd()), 2);
  EXPECT_EQ(MustCompile("-(2^0.5)", 0, 0).num_nodes(), 1u);
  EXPECT_EQ(MustCompile("x1^(1 + 1)", 1, 0).num_nodes(), 2u);  // constant exponent fused into the power
  const CompiledExpression indices = MustCompile("x2 + xi3 * x1", 3, 4);
  EXPECT_EQ(indices.max_x_index(), 2);
  EXPECT_EQ(indices.max_xi_index(), 3);
  const CompiledExpression constant = MustCompile("3", 2, 2);
  EXPECT_EQ(constant.max_x_index(), 0);
  EXPECT_EQ(constant.max_xi_index(), 0);
  // Only max_*_index entries are needed.
  EXPECT_DOUBLE_EQ(constant.Evaluate<double>(Eigen::VectorXd(), Eigen::VectorXd()), 3);
  // Copies evaluate like the original.
  const CompiledExpression copy = folded;
  EXPECT_DOUBLE_EQ(copy.Evaluate<double>(AsVector(2), Eigen::VectorXd()), 2);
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

TEST(ExpressionConstraint, CreateAndEvaluate) {
  const std::unique_ptr<ExpressionConstraint> c = MustCreate("x1 * xi1 - x2", 2, 1);
  EXPECT_EQ(c->kind(), ConstraintKind::kExpression);
  EXPECT_EQ(c->text(), "x1 * xi1 - x2");
  EXPECT_EQ(c->num_decision(), 2);
  EXPECT_EQ(c->num_uncertain(), 1);
  EXPECT_EQ(c->AsLinear(), nullptr);
  EXPECT_DOUBLE_EQ(c->Eval(Eigen::Vector2d(2, 1), AsVector(3)), 5);
  EXPECT_EQ(c->compiled().max_xi_index(), 1);
}

TEST(ExpressionConstraint, PlainConstraintAcceptsOnlyX) {
  const std::unique_ptr<ExpressionConstraint> c = MustCreate("x1^2 + sin(x2)", 2, 0);
  const Eigen::Vector2d x(0.3, -0.4);
  EXPECT_DOUBLE_EQ(c->Eval(x, Eigen::VectorXd()), 0.09 + std::sin(-0.4));
  const ConstraintHessianInX h = EvalHessianInX(*c, x, Eigen::VectorXd());
  EXPECT_DOUBLE_EQ(h.hess_x(0, 0), 2);
  EXPECT_DOUBLE_EQ(h.hess_x(1, 1), -std::sin(-0.4));
  EXPECT_EQ(EvalGradientNorm(*c, x, Eigen::VectorXd(), true).norm, 0);

  const auto bad = ExpressionConstraint::Create("x1 + xi1", 2, 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "position 6: index 1 of xi is out of range (m = 0)");
  EXPECT_EQ(bad.status().WithFieldPrefix("/objective").field(), "/objective");
}

TEST(ExpressionConstraint, RejectsBadSizes) {
  const auto no_decision = ExpressionConstraint::Create("1", 0, 0);
  ASSERT_FALSE(no_decision.ok());
  EXPECT_EQ(no_decision.status().message(), "needs at least one decision variable (n = 0)");
  const auto negative = ExpressionConstraint::Create("x1", 1, -1);
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.status().message(), "number of uncertainties must be non-negative (m = -1)");
  const auto syntax = ExpressionConstraint::Create("x1 +", 1, 0, ExpressionLimits{});
  ASSERT_FALSE(syntax.ok());
  EXPECT_EQ(syntax.status().message(), "position 5: unexpected end of input");
}

TEST(ExpressionConstraint, ConcurrentEvaluationOfOneObject) {
  const std::unique_ptr<ExpressionConstraint> c =
      MustCreate("exp(0.3*x1*xi1) + tanh(x2 - xi2)^2 + max(x1, xi2) / (2 + cos(x2))", 2, 2);
  const Eigen::Vector2d x(0.2, -0.7), xi(0.4, 0.9);
  const double value = c->Eval(x, xi);
  const GradientNormInX reference = EvalGradientNorm(*c, x, xi, true);
  std::vector<std::thread> threads;
  std::vector<int> mismatches(8, 0);
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 200; ++i) {
        if (c->Eval(x, xi) != value) ++mismatches[t];
        if (i % 20 == 0 && EvalGradientNorm(*c, x, xi, true).hess_x != reference.hess_x) ++mismatches[t];
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < 8; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
}

}  // namespace
}  // namespace drc
