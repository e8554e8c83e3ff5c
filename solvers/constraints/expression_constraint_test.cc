#include "solvers/constraints/expression_constraint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/expression_test_helpers.h"

namespace drc {
namespace {

using namespace expression_testing;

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
