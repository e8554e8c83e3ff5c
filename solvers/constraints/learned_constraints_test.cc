#include <cmath>
#include <limits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/mlp_constraint.h"
#include "solvers/constraints/svm_constraint.h"

namespace drc {
namespace {

using ::testing::HasSubstr;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// ---- SVM -------------------------------------------------------------------

Eigen::MatrixXd ThreeSupportVectors() {
  Eigen::MatrixXd support_vectors(3, 2);
  support_vectors << 0.5, -1.0,  //
      2.0, 0.25,                 //
      -1.5, 1.0;
  return support_vectors;
}

TEST(SvmConstraint, ValueMatchesAHandLoop) {
  const Eigen::MatrixXd support_vectors = ThreeSupportVectors();
  const Eigen::Vector3d coefficients(1.5, -0.75, 2.0);
  const double intercept = -0.3, gamma = 0.7;
  auto svm = SvmConstraint::Create(support_vectors, coefficients, intercept, gamma);
  ASSERT_TRUE(svm.ok()) << svm.status().ToString();
  EXPECT_EQ((*svm)->num_decision(), 2);
  EXPECT_EQ((*svm)->num_uncertain(), 2);
  EXPECT_EQ((*svm)->kind(), ConstraintKind::kSvm);

  const Eigen::Vector2d x(0.2, -0.4), xi(0.1, 0.3);
  const double s0 = 0.2 + 0.1, s1 = -0.4 + 0.3;
  double expected = intercept;
  for (int l = 0; l < 3; ++l) {
    const double d0 = support_vectors(l, 0) - s0, d1 = support_vectors(l, 1) - s1;
    expected += coefficients[l] * std::exp(-gamma * (d0 * d0 + d1 * d1));
  }
  EXPECT_NEAR((*svm)->Eval(x, xi), expected, 1e-14);
  // Only the sum x + xi matters.
  EXPECT_NEAR((*svm)->Eval(Eigen::Vector2d(0.3, -0.1), Eigen::Vector2d(0, 0)), expected, 1e-14);
}

TEST(SvmConstraint, GradientMatchesClosedForm) {
  // One support vector: dC/ds = -2 gamma c (s - s_1) exp(-gamma ||s - s_1||^2).
  Eigen::MatrixXd support_vectors(1, 2);
  support_vectors << 1.0, -2.0;
  auto svm = SvmConstraint::Create(support_vectors, Eigen::VectorXd::Constant(1, 3.0), 0.5, 0.25);
  ASSERT_TRUE(svm.ok());
  const Eigen::Vector2d x(0.5, 0.0), xi(0.0, -1.0);
  const Eigen::Vector2d offset(0.5 - 1.0, -1.0 + 2.0);
  const double kernel = std::exp(-0.25 * offset.squaredNorm());
  const ConstraintGradients gradients = EvalGradients(**svm, x, xi);
  EXPECT_NEAR(gradients.value, 3.0 * kernel + 0.5, 1e-14);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(gradients.grad_x[k], -2 * 0.25 * 3.0 * offset[k] * kernel, 1e-14);
    EXPECT_NEAR(gradients.grad_xi[k], -2 * 0.25 * 3.0 * offset[k] * kernel, 1e-14);
  }
}

TEST(SvmConstraint, RkhsNormOfTwoSupportVectorsIsClosedForm) {
  Eigen::MatrixXd support_vectors(2, 3);
  support_vectors << 0.0, 1.0, 2.0,  //
      1.0, -1.0, 0.5;
  const double c1 = 1.25, c2 = -0.5, gamma = 0.3;
  const double squared_distance = 1.0 + 4.0 + 2.25;
  auto svm = SvmConstraint::Create(support_vectors, Eigen::Vector2d(c1, c2), 4.0, gamma);
  ASSERT_TRUE(svm.ok());
  const double expected =
      std::sqrt(c1 * c1 + c2 * c2 + 2 * c1 * c2 * std::exp(-gamma * squared_distance));
  EXPECT_NEAR((*svm)->RkhsNorm(), expected, 1e-14);
}

TEST(SvmConstraint, RkhsNormOfOneSupportVectorIsTheCoefficientsMagnitude) {
  auto svm = SvmConstraint::Create(Eigen::MatrixXd::Constant(1, 2, 0.7), Eigen::VectorXd::Constant(1, -2.5),
                                   0, 1);
  ASSERT_TRUE(svm.ok());
  EXPECT_DOUBLE_EQ((*svm)->RkhsNorm(), 2.5);
}

TEST(SvmConstraint, RkhsNormOfCancellingDuplicatesIsZeroNotNan) {
  Eigen::MatrixXd support_vectors(2, 2);
  support_vectors << 0.3, 0.4,  //
      0.3, 0.4;
  auto svm = SvmConstraint::Create(support_vectors, Eigen::Vector2d(1.0 / 3.0, -1.0 / 3.0), 0, 0.9);
  ASSERT_TRUE(svm.ok());
  EXPECT_EQ((*svm)->RkhsNorm(), 0.0);
}

TEST(SvmConstraint, ExposesItsParametersAndItself) {
  const Eigen::Vector3d coefficients(1, 2, 3);
  auto svm = SvmConstraint::Create(ThreeSupportVectors(), coefficients, -1.5, 0.125);
  ASSERT_TRUE(svm.ok());
  const UncertainConstraint& base = **svm;
  EXPECT_EQ(base.AsSvm(), svm->get());
  EXPECT_EQ(base.AsLinear(), nullptr);
  EXPECT_EQ((*svm)->support_vectors(), ThreeSupportVectors());
  EXPECT_EQ((*svm)->coefficients(), Eigen::VectorXd(coefficients));
  EXPECT_EQ((*svm)->intercept(), -1.5);
  EXPECT_EQ((*svm)->gamma(), 0.125);
  // gamma = 1 / (2 sigma^2) with sigma = 2.
  EXPECT_DOUBLE_EQ((*svm)->bandwidth(), 2.0);
}

struct SvmErrorCase {
  const char* description;
  Eigen::MatrixXd support_vectors;
  Eigen::VectorXd coefficients;
  double intercept;
  double gamma;
  const char* field;
  const char* message_part;
};

TEST(SvmConstraint, RejectsBadInputWithItsField) {
  const Eigen::MatrixXd good = ThreeSupportVectors();
  const Eigen::VectorXd coefficients = Eigen::Vector3d(1, -1, 0.5);
  Eigen::MatrixXd infinite_entry = good;
  infinite_entry(1, 0) = kInfinity;
  Eigen::MatrixXd nan_entry = good;
  nan_entry(2, 1) = kNan;
  Eigen::VectorXd nan_coefficient = coefficients;
  nan_coefficient[1] = kNan;
  const std::vector<SvmErrorCase> cases = {
      {"no support vectors", Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), 0, 1, "/support_vectors",
       "at least one"},
      {"no coordinates", Eigen::MatrixXd(3, 0), coefficients, 0, 1, "/support_vectors", "at least one"},
      {"infinite entry", infinite_entry, coefficients, 0, 1, "/support_vectors/1/0", "finite"},
      {"nan entry", nan_entry, coefficients, 0, 1, "/support_vectors/2/1", "finite"},
      {"too few coefficients", good, Eigen::Vector2d(1, 2), 0, 1, "/coefficients",
       "has 2 entries but there are 3 support vectors"},
      {"too many coefficients", good, Eigen::Vector4d(1, 2, 3, 4), 0, 1, "/coefficients",
       "has 4 entries but there are 3 support vectors"},
      {"nan coefficient", good, nan_coefficient, 0, 1, "/coefficients/1", "finite"},
      {"nan intercept", good, coefficients, kNan, 1, "/intercept", "finite"},
      {"infinite intercept", good, coefficients, -kInfinity, 1, "/intercept", "finite"},
      {"zero gamma", good, coefficients, 0, 0, "/gamma", "positive"},
      {"negative gamma", good, coefficients, 0, -2, "/gamma", "positive"},
      {"infinite gamma", good, coefficients, 0, kInfinity, "/gamma", "finite"},
      {"nan gamma", good, coefficients, 0, kNan, "/gamma", "finite"},
  };
  for (const SvmErrorCase& error_case : cases) {
    SCOPED_TRACE(error_case.description);
    auto svm = SvmConstraint::Create(error_case.support_vectors, error_case.coefficients,
                                     error_case.intercept, error_case.gamma);
    ASSERT_FALSE(svm.ok());
    EXPECT_EQ(svm.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(svm.status().field(), error_case.field);
    EXPECT_THAT(svm.status().message(), HasSubstr(error_case.message_part));
  }
}

// ---- MLP -------------------------------------------------------------------

MlpLayer Layer(Eigen::MatrixXd weights, Eigen::VectorXd bias, MlpActivation activation) {
  return MlpLayer{std::move(weights), std::move(bias), activation};
}

Eigen::MatrixXd Matrix2x2(double a, double b, double c, double d) {
  Eigen::MatrixXd matrix(2, 2);
  matrix << a, b, c, d;
  return matrix;
}

Eigen::MatrixXd Row(double a, double b) {
  Eigen::MatrixXd row(1, 2);
  row << a, b;
  return row;
}

TEST(MlpConstraint, TinyNetworkMatchesHandComputation) {
  // s = x + xi = (0.5, -1); hidden h = tanh(W1 s + b1); C = w2.h + b2.
  std::vector<MlpLayer> layers = {
      Layer(Matrix2x2(1.0, 2.0, -0.5, 0.25), Eigen::Vector2d(0.1, -0.2), MlpActivation::kTanh),
      Layer(Row(3.0, -1.0), Eigen::VectorXd::Constant(1, 0.5), MlpActivation::kIdentity),
  };
  auto mlp = MlpConstraint::Create(layers);
  ASSERT_TRUE(mlp.ok()) << mlp.status().ToString();
  EXPECT_EQ((*mlp)->num_decision(), 2);
  EXPECT_EQ((*mlp)->num_uncertain(), 2);
  EXPECT_EQ((*mlp)->kind(), ConstraintKind::kMlp);
  EXPECT_EQ((*mlp)->layers().size(), 2u);
  EXPECT_EQ((*mlp)->AsSvm(), nullptr);

  const double h0 = std::tanh(1.0 * 0.5 + 2.0 * -1.0 + 0.1);    // tanh(-1.4)
  const double h1 = std::tanh(-0.5 * 0.5 + 0.25 * -1.0 - 0.2);  // tanh(-0.7)
  const double expected = 3.0 * h0 - 1.0 * h1 + 0.5;
  EXPECT_NEAR((*mlp)->Eval(Eigen::Vector2d(0.25, -1.5), Eigen::Vector2d(0.25, 0.5)), expected, 1e-14);

  // dC/ds_k = sum_j w2_j (1 - h_j^2) W1_jk.
  const ConstraintGradients gradients =
      EvalGradients(**mlp, Eigen::Vector2d(0.25, -1.5), Eigen::Vector2d(0.25, 0.5));
  const double slope0 = 3.0 * (1 - h0 * h0), slope1 = -1.0 * (1 - h1 * h1);
  EXPECT_NEAR(gradients.grad_x[0], slope0 * 1.0 + slope1 * -0.5, 1e-14);
  EXPECT_NEAR(gradients.grad_x[1], slope0 * 2.0 + slope1 * 0.25, 1e-14);
  EXPECT_NEAR(gradients.grad_xi[1], slope0 * 2.0 + slope1 * 0.25, 1e-14);
}

// A one-input, one-output layer z = weight * s + bias with `activation`.
double SingleUnit(MlpActivation activation, double weight, double bias, double s) {
  auto mlp = MlpConstraint::Create(
      {Layer(Eigen::MatrixXd::Constant(1, 1, weight), Eigen::VectorXd::Constant(1, bias), activation)});
  EXPECT_TRUE(mlp.ok());
  return (*mlp)->Eval(Eigen::VectorXd::Constant(1, s), Eigen::VectorXd::Zero(1));
}

TEST(MlpConstraint, EachActivationHasItsTextbookValue) {
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kIdentity, 2, 1, 0.75), 2.5);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kTanh, 2, 1, 0.75), std::tanh(2.5));
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kRelu, 2, 1, 0.75), 2.5);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kRelu, 2, 1, -0.75), 0.0);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSoftplus, 1, 0, 0), std::log(2.0));
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSoftplus, 1, 0, 1.5), std::log(1 + std::exp(1.5)));
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSoftplus, 1, 0, -1.5), std::log(1 + std::exp(-1.5)));
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSigmoid, 1, 0, 0), 0.5);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSigmoid, 1, 0, 1.5), 1 / (1 + std::exp(-1.5)));
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSigmoid, 1, 0, -1.5), 1 / (1 + std::exp(1.5)));
}

TEST(MlpConstraint, SaturatedActivationsStayFinite) {
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSoftplus, 1, 0, 1000), 1000);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSoftplus, 1, 0, -1000), 0);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSoftplus, 1, 0, -30), std::exp(-30.0) - std::exp(-60.0) / 2);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSigmoid, 1, 0, 1000), 1);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSigmoid, 1, 0, -1000), 0);
  EXPECT_DOUBLE_EQ(SingleUnit(MlpActivation::kSigmoid, 1, 0, -40), std::exp(-40.0) / (1 + std::exp(-40.0)));
  for (MlpActivation activation : {MlpActivation::kTanh, MlpActivation::kSoftplus, MlpActivation::kSigmoid}) {
    SCOPED_TRACE(MlpActivationName(activation));
    for (double s : {-1000.0, 1000.0}) {
      // Two layers so the third derivatives pass through a saturated unit.
      std::vector<MlpLayer> layers = {
          Layer(Eigen::MatrixXd::Constant(1, 2, 1.0), Eigen::VectorXd::Zero(1), activation),
          Layer(Eigen::MatrixXd::Constant(1, 1, 2.0), Eigen::VectorXd::Zero(1), activation),
      };
      auto mlp = MlpConstraint::Create(layers);
      ASSERT_TRUE(mlp.ok());
      const Eigen::Vector2d x(s, 0.5), xi(0.0, 0.25);
      EXPECT_TRUE(std::isfinite((*mlp)->Eval(x, xi)));
      const ConstraintGradients gradients = EvalGradients(**mlp, x, xi);
      EXPECT_TRUE(gradients.grad_x.allFinite());
      EXPECT_TRUE(gradients.grad_xi.allFinite());
      EXPECT_TRUE(EvalHessianInX(**mlp, x, xi).hess_x.allFinite());
      const GradientNormInX norm = EvalGradientNorm(**mlp, x, xi, true);
      EXPECT_TRUE(std::isfinite(norm.norm));
      EXPECT_TRUE(norm.mixed.allFinite());
      EXPECT_TRUE(norm.grad_x.allFinite());
      EXPECT_TRUE(norm.hess_x.allFinite());
    }
  }
}

TEST(MlpConstraint, ReluDerivativeIsZeroAtTheKinkAndOneAbove) {
  auto mlp = MlpConstraint::Create(
      {Layer(Eigen::MatrixXd::Constant(1, 1, 1.0), Eigen::VectorXd::Zero(1), MlpActivation::kRelu)});
  ASSERT_TRUE(mlp.ok());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  EXPECT_EQ(EvalGradients(**mlp, zero, zero).grad_x[0], 0.0);
  EXPECT_EQ(EvalGradients(**mlp, Eigen::VectorXd::Constant(1, -0.5), zero).grad_x[0], 0.0);
  EXPECT_EQ(EvalGradients(**mlp, Eigen::VectorXd::Constant(1, 0.5), zero).grad_x[0], 1.0);
}

TEST(MlpActivation, ParsesEveryNameAndRoundTrips) {
  for (MlpActivation activation : {MlpActivation::kIdentity, MlpActivation::kTanh, MlpActivation::kRelu,
                                   MlpActivation::kSoftplus, MlpActivation::kSigmoid}) {
    auto parsed = ParseMlpActivation(MlpActivationName(activation));
    ASSERT_TRUE(parsed.ok()) << MlpActivationName(activation);
    EXPECT_EQ(*parsed, activation);
  }
  EXPECT_STREQ(MlpActivationName(MlpActivation::kSoftplus), "softplus");
  EXPECT_EQ(*ParseMlpActivation("tanh"), MlpActivation::kTanh);
}

TEST(MlpActivation, RejectsUnknownNames) {
  for (const char* name : {"", "Tanh", "elu", "relu "}) {
    auto parsed = ParseMlpActivation(name);
    ASSERT_FALSE(parsed.ok()) << name;
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(parsed.status().field(), "");
    EXPECT_THAT(parsed.status().message(), HasSubstr("softplus"));
  }
}

struct MlpErrorCase {
  const char* description;
  std::vector<MlpLayer> layers;
  const char* field;
  const char* message_part;
};

TEST(MlpConstraint, RejectsBadInputWithItsField) {
  const MlpLayer three_from_two = Layer(Eigen::MatrixXd::Ones(3, 2), Eigen::VectorXd::Zero(3), MlpActivation::kTanh);
  const MlpLayer one_from_three = Layer(Eigen::MatrixXd::Ones(1, 3), Eigen::VectorXd::Zero(1), MlpActivation::kIdentity);
  MlpLayer nan_weight = three_from_two;
  nan_weight.weights(1, 0) = kNan;
  MlpLayer infinite_bias = one_from_three;
  infinite_bias.bias[0] = kInfinity;
  MlpLayer unknown_activation = three_from_two;
  unknown_activation.activation = static_cast<MlpActivation>(42);
  const std::vector<MlpErrorCase> cases = {
      {"no layers", {}, "/layers", "at least one layer"},
      {"no rows", {Layer(Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), MlpActivation::kTanh), one_from_three},
       "/layers/0/weights", "at least one row"},
      {"no columns", {three_from_two, Layer(Eigen::MatrixXd(1, 0), Eigen::VectorXd::Zero(1), MlpActivation::kTanh)},
       "/layers/1/weights", "at least one row and one column"},
      {"columns do not chain",
       {three_from_two, three_from_two, one_from_three},
       "/layers/1/weights", "has 2 columns but the previous layer outputs 3"},
      {"four columns after three outputs",
       {three_from_two, Layer(Eigen::MatrixXd::Ones(1, 4), Eigen::VectorXd::Zero(1), MlpActivation::kIdentity)},
       "/layers/1/weights", "has 4 columns but the previous layer outputs 3"},
      {"vector output", {three_from_two}, "/layers/0/weights", "has 3 rows but the last layer must output 1 value"},
      {"bias too short",
       {Layer(Eigen::MatrixXd::Ones(3, 2), Eigen::VectorXd::Zero(2), MlpActivation::kTanh), one_from_three},
       "/layers/0/bias", "has 2 entries but the weights have 3 rows"},
      {"nan weight", {nan_weight, one_from_three}, "/layers/0/weights/1/0", "finite"},
      {"infinite bias", {three_from_two, infinite_bias}, "/layers/1/bias/0", "finite"},
      {"unknown activation", {unknown_activation, one_from_three}, "/layers/0/activation", "activation"},
  };
  for (const MlpErrorCase& error_case : cases) {
    SCOPED_TRACE(error_case.description);
    auto mlp = MlpConstraint::Create(error_case.layers);
    ASSERT_FALSE(mlp.ok());
    EXPECT_EQ(mlp.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(mlp.status().field(), error_case.field);
    EXPECT_THAT(mlp.status().message(), HasSubstr(error_case.message_part));
  }
}

TEST(MlpConstraint, AcceptsASingleScalarLayer) {
  auto mlp = MlpConstraint::Create({Layer(Row(1.0, -1.0), Eigen::VectorXd::Constant(1, 0.25), MlpActivation::kSigmoid)});
  ASSERT_TRUE(mlp.ok());
  EXPECT_DOUBLE_EQ((*mlp)->Eval(Eigen::Vector2d(1, 0.5), Eigen::Vector2d(0, 0)), 1 / (1 + std::exp(-0.75)));
}

}  // namespace
}  // namespace drc
