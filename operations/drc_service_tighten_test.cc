// Tests of DrcService::Tighten on the request model (no JSON): the scenario,
// gradient, kernel and rkhs_norm counterparts of linear and expression
// constraints. Every expected number is computed here independently of the
// library: by hand, in closed form, or by a direct loop over the definition
// of each robust counterpart g(x).
#include "operations/drc_service.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "operations/drc_service_test_support.h"

namespace drc::operations {
namespace {

// ---- tighten: linear constraint ----------------------------------------------


TEST(DrcServiceTightenLinear, ScenarioClosedFormAndPoint) {
  DrcService service;
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 1}, {-0.5, 0.25}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double b_prime = 3.0 - 1.0;  // b - max_j g.xi_j
  ASSERT_TRUE(response->linear.has_value());
  EXPECT_NEAR(response->linear->b_tightened, b_prime, kTight);
  EXPECT_THAT(response->linear->a, ::testing::ElementsAre(1.0, 2.0));
  EXPECT_EQ(response->scenario_count, 3);
  EXPECT_EQ(response->epsilon, 0.0);
  ASSERT_EQ(response->points.size(), 2u);
  for (const api::TightenPoint& point : response->points) {
    const double expected = Dot(kLinear.a, point.x) - b_prime;
    EXPECT_NEAR(point.robust_value, expected, kTight);
    EXPECT_NEAR(point.scenario_value, expected, kTight);
    EXPECT_NEAR(point.regularizer, 0.0, kTight);
    EXPECT_EQ(point.argmax_scenario, 1);
    EXPECT_EQ(point.satisfied, expected <= 0);
    ASSERT_EQ(point.gradient.size(), 2u);
    EXPECT_NEAR(point.gradient[0], 1.0, kTight);
    EXPECT_NEAR(point.gradient[1], 2.0, kTight);
    EXPECT_FALSE(point.certificate.has_value());
  }
  // x = (1, 1): 3 - 2 = 1 > 0; x = (-0.5, 0.25): 0 - 2 = -2 <= 0.
  EXPECT_FALSE(response->points[0].satisfied);
  EXPECT_TRUE(response->points[1].satisfied);
}

TEST(DrcServiceTightenLinear, GradientSubtractsEpsilonTimesNormOfG) {
  DrcService service;
  const double eps = 0.1;
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(kLinear, kLinearScenarios, Method("gradient", eps), {{1, 1}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double b_prime = 3.0 - 1.0 - eps * std::sqrt(2.0);  // ||g|| = sqrt(2)
  ASSERT_TRUE(response->linear.has_value());
  EXPECT_NEAR(response->linear->b_tightened, b_prime, kTight);
  EXPECT_EQ(response->epsilon, eps);
  const api::TightenPoint& point = response->points.at(0);
  EXPECT_NEAR(point.scenario_value, 3.0 - 2.0, kTight);
  EXPECT_NEAR(point.regularizer, eps * std::sqrt(2.0), kTight);
  EXPECT_NEAR(point.robust_value, 3.0 - b_prime, kTight);
  EXPECT_EQ(point.argmax_scenario, 1);
  EXPECT_NEAR(point.gradient.at(0), 1.0, kTight);
  EXPECT_NEAR(point.gradient.at(1), 2.0, kTight);
}

TEST(DrcServiceTightenLinear, NoPointsStillGivesClosedForm) {
  DrcService service;
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(kLinear, kLinearScenarios, Method("gradient", 0.5), {}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  ASSERT_TRUE(response->linear.has_value());
  EXPECT_NEAR(response->linear->b_tightened, 2.0 - 0.5 * std::sqrt(2.0), kTight);
  EXPECT_TRUE(response->points.empty());
}

TEST(DrcServiceTightenLinear, KernelIsAffineInXWithTheClosedForm) {
  // For a linear C the majorant of C(x, .) is the majorant of C(0, .) shifted
  // by a.x, so g(x) = a.x - b' at every x, including x = 0, and b' is the
  // reported closed form.
  DrcService service;
  api::MethodSpec method = Method("kernel", 0.2);
  method.grid.points_per_dim = 5;
  const double b_star = KernelLinearBound(service, method);
  // The kernel tightening is at least the scenario one (h majorizes C at the
  // scenarios and the norm term is >= 0): b* <= 2.
  EXPECT_LT(b_star, 2.0);
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(kLinear, kLinearScenarios, method, {{0, 0}, {-2, 0.5}, {0.01, 0}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  ASSERT_TRUE(response->linear.has_value());
  EXPECT_NEAR(response->linear->b_tightened, b_star, 1e-6);
  for (const api::TightenPoint& point : response->points) {
    SCOPED_TRACE(::testing::PrintToString(point.x));
    EXPECT_NEAR(point.robust_value, Dot(kLinear.a, point.x) - b_star, 1e-6);
    EXPECT_NEAR(point.gradient.at(0), 1.0, 1e-5);
    EXPECT_NEAR(point.gradient.at(1), 2.0, 1e-5);
  }
}

// ---- tighten: expressions -----------------------------------------------------


double CLin(const api::Vector& x, const api::Vector& xi) { return std::abs(x[1] + xi[1]) - 3; }
double CExp(const api::Vector& x, const api::Vector& xi) {
  return -5 + std::exp(0.1 * (x[0] + xi[0])) - x[1] - xi[1];
}

struct HandMax {
  double value = -std::numeric_limits<double>::infinity();
  int argmax = -1;
};
template <typename F>
HandMax MaxOverScenarios(F constraint, const api::Vector& x, const api::Matrix& scenarios) {
  HandMax out;
  for (size_t j = 0; j < scenarios.size(); ++j) {
    const double value = constraint(x, scenarios[j]);
    if (value > out.value) {
      out.value = value;
      out.argmax = static_cast<int>(j);
    }
  }
  return out;
}

TEST(DrcServiceTightenExpression, AbsConstraintScenarioAndGradient) {
  DrcService service;
  const api::Matrix points = {{0.5, 1.0}, {0, -2.5}, {3, 0.2}};
  const double eps = 0.3;
  for (const std::string name : {"scenario", "gradient"}) {
    SCOPED_TRACE(name);
    StatusOr<api::TightenResponse> response = service.Tighten(
        Tighten(api::ExpressionSpec{"abs(x2 + xi2) - 3"}, kScenarios2, Method(name, eps), points));
    ASSERT_TRUE(response.ok()) << response.status().ToString();
    EXPECT_FALSE(response->linear.has_value());
    ASSERT_EQ(response->points.size(), points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const api::TightenPoint& point = response->points[i];
      const HandMax hand = MaxOverScenarios(CLin, points[i], kScenarios2);
      EXPECT_NEAR(point.scenario_value, hand.value, kTight);
      EXPECT_EQ(point.argmax_scenario, hand.argmax);
      // grad_xi C = (0, sign(x2 + xi2)): norm 1 at every scenario.
      const double regularizer = name == "gradient" ? eps * 1.0 : 0.0;
      EXPECT_NEAR(point.regularizer, regularizer, kTight);
      EXPECT_NEAR(point.robust_value, hand.value + regularizer, kTight);
      EXPECT_EQ(point.satisfied, hand.value + regularizer <= 0);
      // d/dx at the argmax: (0, sign); the norm term is constant in x.
      const double sign = points[i][1] + kScenarios2[static_cast<size_t>(hand.argmax)][1] >= 0 ? 1.0 : -1.0;
      EXPECT_NEAR(point.gradient.at(0), 0.0, kTight);
      EXPECT_NEAR(point.gradient.at(1), sign, kTight);
    }
  }
}

TEST(DrcServiceTightenExpression, ExpConstraintGradientRegularizer) {
  DrcService service;
  const api::Matrix points = {{10, 0}, {0, 1}, {-3, -2}};
  const double eps = 0.25;
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(api::ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, kScenarios2,
                              Method("gradient", eps), points));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  for (size_t i = 0; i < points.size(); ++i) {
    const api::Vector& x = points[i];
    const HandMax hand = MaxOverScenarios(CExp, x, kScenarios2);
    // grad_xi C = (0.1 exp(0.1 (x1 + xi1)), -1).
    double largest = -1;
    double largest_u = 0;
    for (const api::Vector& xi : kScenarios2) {
      const double d1 = 0.1 * std::exp(0.1 * (x[0] + xi[0]));
      const double norm = std::sqrt(d1 * d1 + 1.0);
      if (norm > largest) {
        largest = norm;
        largest_u = x[0] + xi[0];
      }
    }
    const api::TightenPoint& point = response->points[i];
    EXPECT_NEAR(point.scenario_value, hand.value, 1e-12);
    EXPECT_EQ(point.argmax_scenario, hand.argmax);
    EXPECT_NEAR(point.regularizer, eps * largest, 1e-12);
    EXPECT_NEAR(point.robust_value, hand.value + eps * largest, 1e-12);
    // dg/dx1 = 0.1 exp(0.1 u*) + eps * d/dx1 sqrt(0.01 exp(0.2 u) + 1)
    //        = 0.1 exp(0.1 u*) + eps * 0.001 exp(0.2 u) / norm;  dg/dx2 = -1.
    const double u_star = x[0] + kScenarios2[static_cast<size_t>(hand.argmax)][0];
    const double expected_dx1 = 0.1 * std::exp(0.1 * u_star) + eps * 0.001 * std::exp(0.2 * largest_u) / largest;
    EXPECT_NEAR(point.gradient.at(0), expected_dx1, 1e-12);
    EXPECT_NEAR(point.gradient.at(1), -1.0, 1e-12);
  }
}

// ---- tighten: kernel -------------------------------------------------------------


TEST(DrcServiceTightenKernel, CertificateChecksOutFromItsNumbers) {
  DrcService service;
  const double eps = 0.2;
  api::MethodSpec method = Method("kernel", eps);
  method.grid.points_per_dim = 5;
  method.grid.margin = 0.5;
  const api::Matrix points = {{10, 0}, {0, 1}};
  StatusOr<api::TightenResponse> response = service.Tighten(
      Tighten(api::ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, kScenarios2, method, points));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->epsilon, eps);
  for (size_t i = 0; i < points.size(); ++i) {
    SCOPED_TRACE(i);
    const api::TightenPoint& point = response->points[i];
    const HandMax hand = MaxOverScenarios(CExp, points[i], kScenarios2);
    EXPECT_NEAR(point.scenario_value, hand.value, 1e-12);
    EXPECT_EQ(point.argmax_scenario, hand.argmax);
    CheckCertificate(point, kScenarios2, eps, CExp);
    // Default bandwidth: the median heuristic over the scenarios.
    EXPECT_NEAR(point.certificate->bandwidth, MedianPairwiseDistance(kScenarios2), 1e-12);
    // 5 scenarios + a 5 x 5 grid on [min - 0.5, max + 0.5] per coordinate.
    const api::Matrix& support = point.certificate->support_points;
    ASSERT_EQ(support.size(), 5u + 25u);
    EXPECT_NEAR(support[5][0], -0.5 - 0.5, 1e-12);
    EXPECT_NEAR(support[5][1], -0.9 - 0.5, 1e-12);
    EXPECT_NEAR(support.back()[0], 0.4 + 0.5, 1e-12);
    EXPECT_NEAR(support.back()[1], 1.2 + 0.5, 1e-12);
  }
}

TEST(DrcServiceTightenKernel, GivenBandwidthAndAbsConstraint) {
  DrcService service;
  const double eps = 0.1;
  api::MethodSpec method = Method("kernel", eps);
  method.bandwidth = 0.8;
  method.grid.points_per_dim = 4;
  StatusOr<api::TightenResponse> response = service.Tighten(
      Tighten(api::ExpressionSpec{"abs(x2 + xi2) - 3"}, kScenarios2, method, {{0.5, 1.0}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const api::TightenPoint& point = response->points.at(0);
  EXPECT_EQ(point.certificate->bandwidth, 0.8);
  CheckCertificate(point, kScenarios2, eps, CLin);
}

TEST(DrcServiceTightenKernel, RobustValueIncreasesWithEpsilon) {
  DrcService service;
  double previous = -std::numeric_limits<double>::infinity();
  double scenario_value = 0;
  for (double eps : {0.01, 0.1, 0.3, 1.0}) {
    SCOPED_TRACE(eps);
    api::MethodSpec method = Method("kernel", eps);
    method.grid.points_per_dim = 5;
    StatusOr<api::TightenResponse> response = service.Tighten(
        Tighten(api::ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, kScenarios2, method, {{10, 0}}));
    ASSERT_TRUE(response.ok()) << response.status().ToString();
    const api::TightenPoint& point = response->points.at(0);
    scenario_value = point.scenario_value;
    EXPECT_GE(point.robust_value, scenario_value - 1e-9);
    EXPECT_GT(point.robust_value, previous + 1e-6);
    previous = point.robust_value;
  }
}

// ---- rkhs_norm -------------------------------------------------------------------

TEST(DrcServiceTightenRkhsNorm, RegularizerIsEpsilonTimesSqrtCKC) {
  DrcService service;
  api::SvmSpec svm;
  svm.support_vectors = {{0, 0}, {1, 0.5}};
  svm.coefficients = {1.0, -0.5};
  svm.intercept = -0.2;
  svm.gamma = 0.5;
  const double eps = 0.3;
  const api::Matrix scenarios = {{0.1, 0.0}, {-0.2, 0.3}, {0.05, -0.1}};
  const api::Matrix points = {{0.2, 0.1}, {1.0, 0.4}};
  StatusOr<api::TightenResponse> response = service.Tighten(Tighten(svm, scenarios, Method("rkhs_norm", eps), points));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  // K = [[1, k12], [k12, 1]], k12 = exp(-0.5 * (1 + 0.25)); c'Kc = 1 + 0.25 - 2 * 0.5 * k12.
  const double k12 = std::exp(-0.5 * 1.25);
  const double norm = std::sqrt(1.25 - k12);
  auto c = [&](const api::Vector& x, const api::Vector& xi) {
    api::Vector s = {x[0] + xi[0], x[1] + xi[1]};
    double value = svm.intercept;
    for (size_t l = 0; l < 2; ++l) value += svm.coefficients[l] * std::exp(-svm.gamma * SquaredDistance(s, svm.support_vectors[l]));
    return value;
  };
  for (size_t i = 0; i < points.size(); ++i) {
    const api::TightenPoint& point = response->points[i];
    const HandMax hand = MaxOverScenarios(c, points[i], scenarios);
    EXPECT_NEAR(point.scenario_value, hand.value, 1e-12);
    EXPECT_EQ(point.argmax_scenario, hand.argmax);
    EXPECT_NEAR(point.regularizer, eps * norm, 1e-12);
    EXPECT_NEAR(point.robust_value, hand.value + eps * norm, 1e-12);
  }
}

TEST(DrcServiceTightenRkhsNorm, NonSvmIsRejectedAtMethodName) {
  DrcService service;
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(kLinear, kLinearScenarios, Method("rkhs_norm", 0.1), {{1, 1}}));
  ExpectError(response.status(), StatusCode::kInvalidArgument, "/method/name");
  response = service.Tighten(
      Tighten(api::ExpressionSpec{"x1 + xi1"}, {{0.0}, {1.0}}, Method("rkhs_norm", 0.1), {{1}}));
  ExpectError(response.status(), StatusCode::kInvalidArgument, "/method/name");
}


TEST(DrcServiceTightenKernel, PointsCarryTheMajorantSolveStatus) {
  DrcService service;
  api::MethodSpec kernel = Method("kernel", 0.2);
  kernel.grid.points_per_dim = 5;
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(api::ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, kScenarios2, kernel,
                              {{10, 0}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->points[0].status, "optimal");
  StatusOr<api::TightenResponse> linear = service.Tighten(Tighten(kLinear, kLinearScenarios, kernel, {}));
  ASSERT_TRUE(linear.ok()) << linear.status().ToString();
  ASSERT_TRUE(linear->linear.has_value());
  EXPECT_EQ(linear->linear->status, "optimal");
  // Other methods have no solve to report.
  StatusOr<api::TightenResponse> gradient =
      service.Tighten(Tighten(kLinear, kLinearScenarios, Method("gradient", 0.1), {{0, 0}}));
  ASSERT_TRUE(gradient.ok()) << gradient.status().ToString();
  EXPECT_FALSE(gradient->points[0].status.has_value());
  EXPECT_FALSE(gradient->linear->status.has_value());
}


}  // namespace
}  // namespace drc::operations
