#include "solvers/constraints/constraint_derivatives.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solvers/constraints/linear_constraint.h"
#include "solvers/constraints/mlp_constraint.h"
#include "solvers/constraints/svm_constraint.h"

namespace drc {
namespace {

// Every exact derivative is checked against central differences of the next
// lower-order exact quantity, so each level only has to be right relative to
// the one below it, and the lowest level (the double value) is itself
// checked against hand computations in learned_constraints_test.cc.

constexpr double kStep = 1e-5;
constexpr double kRelativeTolerance = 1e-6;
constexpr int kPointsPerCase = 6;

// Central difference Jacobian of `function`: R^k -> R^r at `point` (r x k).
Eigen::MatrixXd FiniteDifferenceJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& function,
                                         const Eigen::VectorXd& point) {
  const Eigen::VectorXd center = function(point);
  Eigen::MatrixXd jacobian(center.size(), point.size());
  for (Eigen::Index i = 0; i < point.size(); ++i) {
    Eigen::VectorXd plus = point, minus = point;
    plus[i] += kStep;
    minus[i] -= kStep;
    jacobian.col(i) = (function(plus) - function(minus)) / (2 * kStep);
  }
  return jacobian;
}

Eigen::VectorXd FiniteDifferenceGradient(const std::function<double(const Eigen::VectorXd&)>& function,
                                         const Eigen::VectorXd& point) {
  const Eigen::MatrixXd jacobian = FiniteDifferenceJacobian(
      [&](const Eigen::VectorXd& p) { return Eigen::VectorXd::Constant(1, function(p)); }, point);
  return jacobian.row(0).transpose();
}

void ExpectClose(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected, double relative_tolerance,
                 const std::string& what) {
  ASSERT_EQ(actual.rows(), expected.rows()) << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << what;
  if (actual.size() == 0) return;
  const double scale = std::max(1.0, expected.lpNorm<Eigen::Infinity>());
  EXPECT_LE((actual - expected).lpNorm<Eigen::Infinity>(), relative_tolerance * scale)
      << what << "\nactual:\n" << actual << "\nexpected:\n" << expected;
}

struct DerivativeCase {
  std::string name;
  std::unique_ptr<UncertainConstraint> constraint;
  /// For networks with relu: the layers, so points near a kink (where
  /// central differences straddle two pieces) can be skipped.
  std::vector<MlpLayer> relu_layers;
};

Eigen::MatrixXd RandomMatrix(std::mt19937& generator, int rows, int columns, double scale) {
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::MatrixXd matrix(rows, columns);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < columns; ++j) matrix(i, j) = normal(generator);
  }
  return matrix;
}

Eigen::VectorXd RandomVector(std::mt19937& generator, int size, double scale) {
  return RandomMatrix(generator, size, 1, scale).col(0);
}

std::vector<MlpLayer> RandomNetwork(std::mt19937& generator, const std::vector<int>& widths,
                                    const std::vector<MlpActivation>& activations) {
  std::vector<MlpLayer> layers;
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    layers.push_back(MlpLayer{RandomMatrix(generator, widths[i + 1], widths[i], 0.9),
                              RandomVector(generator, widths[i + 1], 0.5), activations[i]});
  }
  return layers;
}

bool UsesRelu(const std::vector<MlpLayer>& layers) {
  return std::any_of(layers.begin(), layers.end(),
                     [](const MlpLayer& layer) { return layer.activation == MlpActivation::kRelu; });
}

std::vector<DerivativeCase> AllCases() {
  std::mt19937 generator(20210607);
  std::vector<DerivativeCase> cases;

  // n = 3 differs from m = 2 so that shape mix-ups cannot pass.
  auto linear = LinearConstraint::Create(Eigen::Vector3d(1.5, -2, 0.25), Eigen::Vector2d(3, -0.5), 0.7);
  EXPECT_TRUE(linear.ok());
  cases.push_back({"linear", std::move(linear).value(), {}});

  auto svm = SvmConstraint::Create(RandomMatrix(generator, 5, 3, 1.0), RandomVector(generator, 5, 1.0), -0.2, 0.4);
  EXPECT_TRUE(svm.ok());
  cases.push_back({"svm", std::move(svm).value(), {}});

  for (MlpActivation activation : {MlpActivation::kIdentity, MlpActivation::kTanh, MlpActivation::kRelu,
                                   MlpActivation::kSoftplus, MlpActivation::kSigmoid}) {
    std::vector<MlpLayer> layers = RandomNetwork(generator, {3, 4, 3, 1}, {activation, activation, activation});
    auto mlp = MlpConstraint::Create(layers);
    EXPECT_TRUE(mlp.ok());
    cases.push_back({std::string("mlp_") + MlpActivationName(activation), std::move(mlp).value(),
                     UsesRelu(layers) ? layers : std::vector<MlpLayer>{}});
  }
  std::vector<MlpLayer> mixed = RandomNetwork(
      generator, {3, 5, 4, 4, 3, 1},
      {MlpActivation::kTanh, MlpActivation::kRelu, MlpActivation::kSoftplus, MlpActivation::kSigmoid,
       MlpActivation::kIdentity});
  auto mlp = MlpConstraint::Create(mixed);
  EXPECT_TRUE(mlp.ok());
  cases.push_back({"mlp_mixed", std::move(mlp).value(), mixed});
  return cases;
}

// The smallest |pre-activation| of any relu unit at input s.
double DistanceToReluKink(const std::vector<MlpLayer>& layers, const Eigen::VectorXd& s) {
  double distance = INFINITY;
  Eigen::VectorXd activations = s;
  for (const MlpLayer& layer : layers) {
    const Eigen::VectorXd z = layer.weights * activations + layer.bias;
    if (layer.activation == MlpActivation::kRelu) distance = std::min(distance, z.cwiseAbs().minCoeff());
    activations = z.unaryExpr([&](double value) { return ApplyMlpActivation(layer.activation, value); });
  }
  return distance;
}

// Evaluates on scalar T with every input an undifferentiated constant.
template <typename T>
double ValueOnScalar(const UncertainConstraint& constraint, const Eigen::VectorXd& x, const Eigen::VectorXd& xi) {
  VectorX<T> x_lifted(x.size()), xi_lifted(xi.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x_lifted[i] = Constant<T>(x[i]);
  for (Eigen::Index k = 0; k < xi.size(); ++k) xi_lifted[k] = Constant<T>(xi[k]);
  return ValueOf(constraint.Eval(x_lifted, xi_lifted));
}

void CheckAtPoint(const UncertainConstraint& constraint, const Eigen::VectorXd& x, const Eigen::VectorXd& xi) {
  const int n = constraint.num_decision();
  const double value = constraint.Eval(x, xi);

  // The AutoDiff value is the double value, bit for bit, on every scalar.
  EXPECT_EQ(ValueOnScalar<AutoDiff>(constraint, x, xi), value);
  EXPECT_EQ(ValueOnScalar<AutoDiff2>(constraint, x, xi), value);
  EXPECT_EQ(ValueOnScalar<AutoDiff3>(constraint, x, xi), value);

  // First derivatives against differences of the value.
  const ConstraintGradients gradients = EvalGradients(constraint, x, xi);
  EXPECT_EQ(gradients.value, value);
  const auto value_in_x = [&](const Eigen::VectorXd& p) { return constraint.Eval(p, xi); };
  const auto value_in_xi = [&](const Eigen::VectorXd& p) { return constraint.Eval(x, p); };
  ExpectClose(gradients.grad_x, FiniteDifferenceGradient(value_in_x, x), kRelativeTolerance, "grad_x");
  ExpectClose(gradients.grad_xi, FiniteDifferenceGradient(value_in_xi, xi), kRelativeTolerance, "grad_xi");

  // Hessian in x against differences of the exact gradient.
  const ConstraintHessianInX hessian = EvalHessianInX(constraint, x, xi);
  EXPECT_EQ(hessian.value, value);
  ExpectClose(hessian.grad_x, gradients.grad_x, 1e-13, "hessian grad_x vs gradients");
  const auto grad_x_in_x = [&](const Eigen::VectorXd& p) { return EvalGradients(constraint, p, xi).grad_x; };
  ExpectClose(hessian.hess_x, FiniteDifferenceJacobian(grad_x_in_x, x), kRelativeTolerance, "hess_x");
  ExpectClose(hessian.hess_x, hessian.hess_x.transpose(), 0, "hess_x symmetry");

  // The gradient regularizer r(x) = ||grad_xi C(x, xi)|| and its derivatives.
  const GradientNormInX norm = EvalGradientNorm(constraint, x, xi, true);
  ExpectClose(norm.grad_xi, gradients.grad_xi, 1e-13, "norm grad_xi vs gradients");
  EXPECT_NEAR(norm.norm, gradients.grad_xi.norm(), 1e-13 * std::max(1.0, norm.norm));
  const auto grad_xi_in_x = [&](const Eigen::VectorXd& p) { return EvalGradients(constraint, p, xi).grad_xi; };
  ExpectClose(norm.mixed, FiniteDifferenceJacobian(grad_xi_in_x, x), kRelativeTolerance, "mixed");
  const auto norm_in_x = [&](const Eigen::VectorXd& p) { return EvalGradients(constraint, p, xi).grad_xi.norm(); };
  ExpectClose(norm.grad_x, FiniteDifferenceGradient(norm_in_x, x), kRelativeTolerance, "norm grad_x");
  const auto norm_grad_in_x = [&](const Eigen::VectorXd& p) {
    return EvalGradientNorm(constraint, p, xi, false).grad_x;
  };
  ASSERT_EQ(norm.hess_x.rows(), n);
  ExpectClose(norm.hess_x, FiniteDifferenceJacobian(norm_grad_in_x, x), kRelativeTolerance, "norm hess_x");

  // Without the Hessian the two-level path must agree with the three-level one.
  const GradientNormInX first_order = EvalGradientNorm(constraint, x, xi, false);
  EXPECT_NEAR(first_order.norm, norm.norm, 1e-13 * std::max(1.0, norm.norm));
  ExpectClose(first_order.grad_xi, norm.grad_xi, 1e-13, "first-order grad_xi");
  ExpectClose(first_order.mixed, norm.mixed, 1e-13, "first-order mixed");
  ExpectClose(first_order.grad_x, norm.grad_x, 1e-13, "first-order grad_x");
  EXPECT_EQ(first_order.hess_x.size(), 0);
}

TEST(ConstraintDerivativesAgainstFiniteDifferences, EveryConstructibleKind) {
  std::mt19937 generator(42);
  for (const DerivativeCase& derivative_case : AllCases()) {
    SCOPED_TRACE(derivative_case.name);
    const UncertainConstraint& constraint = *derivative_case.constraint;
    int checked = 0;
    for (int attempt = 0; attempt < 10 * kPointsPerCase && checked < kPointsPerCase; ++attempt) {
      const Eigen::VectorXd x = RandomVector(generator, constraint.num_decision(), 1.0);
      const Eigen::VectorXd xi = RandomVector(generator, constraint.num_uncertain(), 0.5);
      if (!derivative_case.relu_layers.empty() && DistanceToReluKink(derivative_case.relu_layers, x + xi) < 1e-3) {
        continue;
      }
      SCOPED_TRACE("point " + std::to_string(checked));
      CheckAtPoint(constraint, x, xi);
      ++checked;
    }
    EXPECT_EQ(checked, kPointsPerCase);
  }
}

TEST(ConstraintDerivativesAgainstFiniteDifferences, LearnedKindsDependOnlyOnTheSum) {
  // s = x + xi: the x- and xi-gradients coincide, and so must the mixed
  // derivative and the Hessian in x.
  std::mt19937 generator(7);
  for (const DerivativeCase& derivative_case : AllCases()) {
    if (derivative_case.constraint->kind() == ConstraintKind::kLinear) continue;
    SCOPED_TRACE(derivative_case.name);
    const UncertainConstraint& constraint = *derivative_case.constraint;
    const Eigen::VectorXd x = RandomVector(generator, constraint.num_decision(), 1.0);
    const Eigen::VectorXd xi = RandomVector(generator, constraint.num_uncertain(), 0.5);
    const ConstraintGradients gradients = EvalGradients(constraint, x, xi);
    ExpectClose(gradients.grad_x, gradients.grad_xi, 1e-14, "grad_x vs grad_xi");
    const GradientNormInX norm = EvalGradientNorm(constraint, x, xi, false);
    ExpectClose(norm.mixed, EvalHessianInX(constraint, x, xi).hess_x, 1e-13, "mixed vs hess_x");
  }
}

TEST(ConstraintDerivativesAgainstFiniteDifferences, LinearHasNoCurvature) {
  auto linear = LinearConstraint::Create(Eigen::Vector3d(1.5, -2, 0.25), Eigen::Vector2d(3, -4), 0.7);
  ASSERT_TRUE(linear.ok());
  const Eigen::Vector3d x(0.1, 0.2, 0.3);
  const Eigen::Vector2d xi(-1, 1);
  EXPECT_EQ(EvalHessianInX(**linear, x, xi).hess_x, Eigen::MatrixXd::Zero(3, 3));
  const GradientNormInX norm = EvalGradientNorm(**linear, x, xi, true);
  EXPECT_DOUBLE_EQ(norm.norm, 5);
  EXPECT_EQ(norm.mixed, Eigen::MatrixXd::Zero(2, 3));
  EXPECT_EQ(norm.grad_x, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(norm.hess_x, Eigen::MatrixXd::Zero(3, 3));
}

}  // namespace
}  // namespace drc
