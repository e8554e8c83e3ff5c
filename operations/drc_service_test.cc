// Tests of DrcService on the request model (no JSON). Every expected number
// is computed here independently of the library: by hand, in closed form, or
// by a direct loop over the definition of each robust counterpart g(x).
#include "operations/drc_service.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::operations {
namespace {

using ::testing::HasSubstr;

constexpr double kTight = 1e-12;
constexpr double kSolveTol = 1e-6;

double Dot(const api::Vector& a, const api::Vector& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += a[i] * b[i];
  return sum;
}

double SquaredDistance(const api::Vector& a, const api::Vector& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sum;
}

double Gauss(const api::Vector& a, const api::Vector& b, double bandwidth) {
  return std::exp(-SquaredDistance(a, b) / (2 * bandwidth * bandwidth));
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double MedianPairwiseDistance(const api::Matrix& rows) {
  std::vector<double> distances;
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t j = i + 1; j < rows.size(); ++j) distances.push_back(std::sqrt(SquaredDistance(rows[i], rows[j])));
  }
  return Median(distances);
}

api::MethodSpec Method(const std::string& name, double epsilon = 0) {
  api::MethodSpec method;
  method.name = name;
  method.epsilon = epsilon;
  return method;
}

api::TightenRequest Tighten(api::ConstraintSpec constraint, api::Matrix scenarios, api::MethodSpec method,
                            api::Matrix points) {
  api::TightenRequest request;
  request.constraint = std::move(constraint);
  request.scenarios = std::move(scenarios);
  request.method = std::move(method);
  request.points = std::move(points);
  return request;
}

void ExpectError(const Status& status, StatusCode code, const std::string& field) {
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.code(), code) << status.ToString();
  EXPECT_EQ(status.field(), field) << status.ToString();
}

// ---- tighten: linear constraint ----------------------------------------------

// a = [1, 2], g = [1, -1], b = 3; g.xi_j = 0.3, 1.0, -0.6, so max_j g.xi_j = 1
// at j = 1.
const api::LinearSpec kLinear{{1, 2}, {1, -1}, 3};
const api::Matrix kLinearScenarios = {{0.5, 0.2}, {-1.0, -2.0}, {0.2, 0.8}};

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

// The kernel tightening of the linear constraint above, from a point x0 != 0:
// b* = a.x0 - g(x0). Its certificate is re-checked, so b* is a valid bound.
double KernelLinearBound(DrcService& service, const api::MethodSpec& method);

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

const api::Matrix kScenarios2 = {{0.1, 0.3}, {-0.2, -0.4}, {0.3, 1.2}, {-0.5, -0.9}, {0.4, 0.05}};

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

// Re-checks a certificate from its numbers alone: alpha, scenarios and
// support points give the majorant that bounds C from above.
void CheckCertificate(const api::TightenPoint& point, const api::Matrix& scenarios, double eps,
                      double (*constraint)(const api::Vector&, const api::Vector&)) {
  ASSERT_TRUE(point.certificate.has_value());
  const api::KernelCertificateModel& certificate = *point.certificate;
  const size_t n = scenarios.size();
  ASSERT_EQ(certificate.alpha.size(), n);
  ASSERT_GE(certificate.support_points.size(), n);
  for (size_t j = 0; j < n; ++j) EXPECT_EQ(certificate.support_points[j], scenarios[j]) << j;
  const double bw = certificate.bandwidth;
  ASSERT_GT(bw, 0);
  auto h = [&](const api::Vector& z) {
    double value = certificate.f0;
    for (size_t l = 0; l < n; ++l) value += certificate.alpha[l] * Gauss(scenarios[l], z, bw);
    return value;
  };
  for (size_t s = 0; s < certificate.support_points.size(); ++s) {
    const api::Vector& z = certificate.support_points[s];
    EXPECT_GE(h(z), constraint(point.x, z) - 1e-6) << "support point " << s;
  }
  double quadratic = 0;
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = 0; b < n; ++b) {
      quadratic += certificate.alpha[a] * certificate.alpha[b] * Gauss(scenarios[a], scenarios[b], bw);
    }
  }
  const double norm = std::sqrt(std::max(0.0, quadratic));
  EXPECT_NEAR(certificate.rkhs_norm, norm, 1e-6);
  double max_h = -std::numeric_limits<double>::infinity();
  for (const api::Vector& xi : scenarios) max_h = std::max(max_h, h(xi));
  EXPECT_NEAR(max_h + eps * norm, point.robust_value, 1e-6);
  EXPECT_GE(point.robust_value, point.scenario_value - 1e-9);
  EXPECT_NEAR(point.regularizer, point.robust_value - point.scenario_value, 1e-12);
}

double CLinear(const api::Vector& x, const api::Vector& xi) {
  return Dot(kLinear.a, x) + Dot(kLinear.g, xi) - kLinear.b;
}

double KernelLinearBound(DrcService& service, const api::MethodSpec& method) {
  StatusOr<api::TightenResponse> response = service.Tighten(Tighten(kLinear, kLinearScenarios, method, {{1, 1}}));
  EXPECT_TRUE(response.ok()) << response.status().ToString();
  if (!response.ok()) return std::nan("");
  CheckCertificate(response->points.at(0), kLinearScenarios, method.epsilon, CLinear);
  return 3.0 - response->points.at(0).robust_value;
}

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

// ---- solve -------------------------------------------------------------------------

api::ObjectiveSpec ExprObjective() {
  api::ObjectiveSpec objective;
  objective.expr = "(x1 - 2)^2 + (x2 - 1)^2";
  return objective;
}

api::ObjectiveSpec QuadraticObjectiveSpec() {
  api::ObjectiveSpec objective;
  // 0.5 x'(2I)x - 4 x1 - 2 x2 + 5 = (x1 - 2)^2 + (x2 - 1)^2.
  objective.quadratic = api::QuadraticObjective{{{2, 0}, {0, 2}}, {-4, -2}, 5};
  return objective;
}

api::SolveRequest Solve2(api::ObjectiveSpec objective, std::vector<api::ProgramConstraintSpec> constraints) {
  api::SolveRequest request;
  request.variables.dimension = 2;
  request.objective = std::move(objective);
  request.constraints = std::move(constraints);
  return request;
}

// x1 + xi1 <= 1 over {0.1}, {0.3}, on variable 0 only.
api::ProgramConstraintSpec RobustX1(api::ConstraintSpec constraint, api::MethodSpec method) {
  api::ProgramConstraintSpec spec;
  spec.constraint = std::move(constraint);
  spec.scenarios = {{0.1}, {0.3}};
  spec.method = std::move(method);
  spec.variables = {0};
  return spec;
}

void ExpectOptimum(const StatusOr<api::SolveResponse>& response, double x1, double x2) {
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->status, "optimal");
  ASSERT_EQ(response->x.size(), 2u);
  EXPECT_NEAR(response->x[0], x1, kSolveTol);
  EXPECT_NEAR(response->x[1], x2, kSolveTol);
  const double objective = (x1 - 2) * (x1 - 2) + (x2 - 1) * (x2 - 1);
  EXPECT_NEAR(response->objective, objective, kSolveTol);
}

TEST(DrcServiceSolve, ScenarioLinearConstraintBothObjectiveForms) {
  DrcService service;
  for (bool quadratic : {false, true}) {
    SCOPED_TRACE(quadratic ? "quadratic" : "expr");
    StatusOr<api::SolveResponse> response =
        service.Solve(Solve2(quadratic ? QuadraticObjectiveSpec() : ExprObjective(),
                             {RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("scenario"))}));
    // max_j (x1 + xi1) <= 1  <=>  x1 <= 0.7; the unconstrained optimum x1 = 2 violates it.
    ExpectOptimum(response, 0.7, 1.0);
    if (!response.ok()) continue;
    EXPECT_NEAR(response->objective, 1.69, kSolveTol);
    ASSERT_EQ(response->constraints.size(), 1u);
    EXPECT_NEAR(response->constraints[0].robust_value, 0.0, kSolveTol);
    EXPECT_NEAR(response->constraints[0].slack, -response->constraints[0].robust_value, kTight);
    EXPECT_TRUE(response->constraints[0].satisfied);
    EXPECT_GT(response->iterations, 0);
  }
}

TEST(DrcServiceSolve, GradientMethodTightensByEpsilon) {
  DrcService service;
  for (bool quadratic : {false, true}) {
    SCOPED_TRACE(quadratic ? "quadratic" : "expr");
    // x1 + 0.3 + 0.2 * ||1|| <= 1  <=>  x1 <= 0.5.
    StatusOr<api::SolveResponse> response =
        service.Solve(Solve2(quadratic ? QuadraticObjectiveSpec() : ExprObjective(),
                             {RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("gradient", 0.2))}));
    ExpectOptimum(response, 0.5, 1.0);
    if (response.ok()) {
      EXPECT_NEAR(response->objective, 2.25, kSolveTol);
    }
  }
}

TEST(DrcServiceSolve, ExpressionConstraintMatchesLinear) {
  DrcService service;
  StatusOr<api::SolveResponse> scenario =
      service.Solve(Solve2(ExprObjective(), {RobustX1(api::ExpressionSpec{"x1 + xi1 - 1"}, Method("scenario"))}));
  ExpectOptimum(scenario, 0.7, 1.0);
  StatusOr<api::SolveResponse> gradient = service.Solve(
      Solve2(QuadraticObjectiveSpec(), {RobustX1(api::ExpressionSpec{"x1 + xi1 - 1"}, Method("gradient", 0.2))}));
  ExpectOptimum(gradient, 0.5, 1.0);
}

double CX1(const api::Vector& x, const api::Vector& xi) { return x[0] + xi[0] - 1; }

TEST(DrcServiceSolve, KernelMethodMatchesCertifiedTightening) {
  // b* = 1 - g(1) from a certified tighten at x = 1 (not at 0, where the
  // closed form is computed); the solve must give x1 = min(2, b*).
  DrcService service;
  api::MethodSpec method = Method("kernel", 0.2);
  method.grid.points_per_dim = 5;
  api::TightenRequest tighten = Tighten(api::LinearSpec{{1}, {1}, 1}, {{0.1}, {0.3}}, method, {{1}});
  StatusOr<api::TightenResponse> certified = service.Tighten(tighten);
  ASSERT_TRUE(certified.ok()) << certified.status().ToString();
  CheckCertificate(certified->points.at(0), tighten.scenarios, 0.2, CX1);
  const double b_star = 1 - certified->points.at(0).robust_value;
  EXPECT_LT(b_star, 0.7);
  EXPECT_NEAR(certified->linear->b_tightened, b_star, 1e-6);
  StatusOr<api::SolveResponse> response =
      service.Solve(Solve2(ExprObjective(), {RobustX1(api::LinearSpec{{1}, {1}, 1}, method)}));
  ExpectOptimum(response, b_star, 1.0);
  // The same through an expression (no closed form: the NLP's own kernel rows).
  response = service.Solve(Solve2(ExprObjective(), {RobustX1(api::ExpressionSpec{"x1 + xi1 - 1"}, method)}));
  ExpectOptimum(response, b_star, 1.0);
}

TEST(DrcServiceSolve, KernelMethodTwoDimensionalLinear) {
  // minimize ||x - (2, 1)||^2 s.t. kernel-robust a.x + g.xi <= 3: the
  // projection onto a.x <= b*, a = (1, 2): x = p - (a.p - b*)/5 a.
  DrcService service;
  api::MethodSpec method = Method("kernel", 0.2);
  method.grid.points_per_dim = 5;
  const double b_star = KernelLinearBound(service, method);
  api::ProgramConstraintSpec spec;
  spec.constraint = kLinear;
  spec.scenarios = kLinearScenarios;
  spec.method = method;
  StatusOr<api::SolveResponse> response = service.Solve(Solve2(QuadraticObjectiveSpec(), {spec}));
  const double step = (4 - b_star) / 5;
  ExpectOptimum(response, 2 - step, 1 - 2 * step);
}

TEST(DrcServiceSolve, InfeasibleIsAStatusNotAnError) {
  DrcService service;
  api::SolveRequest request =
      Solve2(ExprObjective(), {RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("scenario"))});
  request.variables.lower = {2, -std::numeric_limits<double>::infinity()};
  StatusOr<api::SolveResponse> response = service.Solve(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->status, "infeasible");
}

TEST(DrcServiceSolve, PlainEqualityConstraint) {
  DrcService service;
  api::ProgramConstraintSpec equality;
  equality.constraint = api::LinearSpec{{1, 1}, {}, 1};
  equality.equality = true;
  // Projection of (2, 1) onto x1 + x2 = 1: (2, 1) - (3 - 1)/2 (1, 1) = (1, 0).
  StatusOr<api::SolveResponse> response = service.Solve(Solve2(QuadraticObjectiveSpec(), {equality}));
  ExpectOptimum(response, 1.0, 0.0);
  if (!response.ok()) return;
  EXPECT_NEAR(response->objective, 2.0, kSolveTol);
  ASSERT_EQ(response->constraints.size(), 1u);
  EXPECT_NEAR(response->constraints[0].robust_value, 0.0, kSolveTol);
  EXPECT_TRUE(response->constraints[0].satisfied);
}

TEST(DrcServiceSolve, PlainNonlinearConstraintUnitDisk) {
  DrcService service;
  api::ProgramConstraintSpec disk;
  disk.constraint = api::ExpressionSpec{"x1^2 + x2^2 - 1"};
  // Projection of (2, 1) onto the unit disk: (2, 1)/sqrt(5); objective (sqrt(5) - 1)^2.
  StatusOr<api::SolveResponse> response = service.Solve(Solve2(ExprObjective(), {disk}));
  ExpectOptimum(response, 2 / std::sqrt(5.0), 1 / std::sqrt(5.0));
  if (response.ok()) {
    EXPECT_NEAR(response->objective, 6 - 2 * std::sqrt(5.0), kSolveTol);
  }
}

TEST(DrcServiceSolve, BoundsAloneWithExpressionObjective) {
  DrcService service;
  api::SolveRequest request = Solve2(ExprObjective(), {});
  request.variables.lower = {-1, -1};
  request.variables.upper = {1.5, 0.25};
  StatusOr<api::SolveResponse> response = service.Solve(request);
  ExpectOptimum(response, 1.5, 0.25);
}

// ---- statistics ----------------------------------------------------------------------

// P(Binomial(N, 1-p) <= d-1) by the direct sum with binomial coefficients.
double BinomialLowerTail(int n, double p, int d) {
  double sum = 0;
  for (int i = 0; i < d; ++i) {
    double binom = 1;
    for (int k = 0; k < i; ++k) binom = binom * (n - k) / (k + 1);
    sum += binom * std::pow(1 - p, i) * std::pow(p, n - i);
  }
  return sum;
}

TEST(DrcServiceStatistics, ScenarioCountPaperNumbers) {
  DrcService service;
  StatusOr<api::ScenarioCountResponse> response = service.ScenarioCount({0.85, 0.15, 2});
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double simplified = 2 / (1 - 0.85) * ((2 - 1) * std::log(2.0) - std::log(0.15));
  EXPECT_NEAR(simplified, 34.536895539, 1e-8);
  EXPECT_NEAR(response->simplified_bound, simplified, 1e-12);
  EXPECT_EQ(response->simplified, 35);
  int exact = 2;
  while (BinomialLowerTail(exact, 0.85, 2) > 0.15) ++exact;
  EXPECT_EQ(exact, 22);
  EXPECT_EQ(response->exact, exact);
}

TEST(DrcServiceStatistics, ScenarioCountOtherNumbersAgainstDirectSum) {
  DrcService service;
  for (auto [p, beta, d] : {std::tuple{0.9, 0.05, 3}, std::tuple{0.95, 0.01, 5}, std::tuple{0.5, 0.5, 1}}) {
    SCOPED_TRACE(d);
    StatusOr<api::ScenarioCountResponse> response = service.ScenarioCount({p, beta, d});
    ASSERT_TRUE(response.ok()) << response.status().ToString();
    const double simplified = 2 / (1 - p) * ((d - 1) * std::log(2.0) - std::log(beta));
    EXPECT_NEAR(response->simplified_bound, simplified, 1e-9);
    EXPECT_EQ(response->simplified, static_cast<int>(std::ceil(simplified)));
    int exact = d;
    while (BinomialLowerTail(exact, p, d) > beta) ++exact;
    EXPECT_EQ(response->exact, exact);
  }
}

TEST(DrcServiceStatistics, ScenarioCountBadInput) {
  DrcService service;
  ExpectError(service.ScenarioCount({1.0, 0.15, 2}).status(), StatusCode::kInvalidArgument, "/level");
  ExpectError(service.ScenarioCount({0.85, 0.0, 2}).status(), StatusCode::kInvalidArgument, "/beta");
  ExpectError(service.ScenarioCount({0.85, 0.15, 0}).status(), StatusCode::kInvalidArgument, "/dimension");
}

TEST(DrcServiceStatistics, RadiusLemma1) {
  DrcService service;
  api::RadiusRequest request;
  request.n = 34;
  request.alpha = 0.05;
  StatusOr<api::RadiusResponse> response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double expected = std::sqrt(1.0 / 34) + std::sqrt(2 * std::log(1 / 0.05) / 34);
  EXPECT_NEAR(expected, 0.5912837, 1e-7);
  EXPECT_NEAR(response->epsilon, expected, 1e-12);
  EXPECT_NEAR(response->concentration, expected, 1e-12);
  EXPECT_EQ(response->shift_mmd, 0.0);
  // C = 4 scales both terms by 2.
  request.kernel_bound = 4;
  response = service.Radius(request);
  ASSERT_TRUE(response.ok());
  EXPECT_NEAR(response->epsilon, 2 * expected, 1e-12);
}

// The paper's U-statistic for N == M, Gretton et al. eq. (3) otherwise.
double DirectMmd2(const api::Matrix& x, const api::Matrix& y, double bw) {
  const size_t n = x.size(), m = y.size();
  if (n == m) {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = 0; j < n; ++j) {
        if (i == j) continue;
        sum += Gauss(x[i], x[j], bw) + Gauss(y[i], y[j], bw) - Gauss(x[i], y[j], bw) - Gauss(x[j], y[i], bw);
      }
    }
    return sum / (static_cast<double>(n) * (n - 1));
  }
  double xx = 0, yy = 0, xy = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j)
      if (i != j) xx += Gauss(x[i], x[j], bw);
  for (size_t i = 0; i < m; ++i)
    for (size_t j = 0; j < m; ++j)
      if (i != j) yy += Gauss(y[i], y[j], bw);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < m; ++j) xy += Gauss(x[i], y[j], bw);
  return xx / (static_cast<double>(n) * (n - 1)) + yy / (static_cast<double>(m) * (m - 1)) -
         2 * xy / (static_cast<double>(n) * m);
}

const api::Matrix kMmdX = {{0.0, 0.1}, {0.5, -0.3}, {1.0, 0.2}, {-0.4, 0.6}};
const api::Matrix kMmdY = {{0.3, 0.4}, {1.2, 0.0}, {0.8, 0.9}, {1.5, -0.2}};
const api::Matrix kMmdY3 = {{0.3, 0.4}, {1.2, 0.0}, {0.8, 0.9}};

TEST(DrcServiceStatistics, MmdEqualSizesAgainstDoubleLoop) {
  DrcService service;
  StatusOr<api::MmdResponse> response = service.Mmd({kMmdX, kMmdY, 0.7});
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double mmd2 = DirectMmd2(kMmdX, kMmdY, 0.7);
  EXPECT_NEAR(response->mmd2_unbiased, mmd2, 1e-12);
  EXPECT_NEAR(response->mmd, std::sqrt(std::max(0.0, mmd2)), 1e-12);
  EXPECT_EQ(response->bandwidth, 0.7);
}

TEST(DrcServiceStatistics, MmdUnequalSizesAndMedianBandwidth) {
  DrcService service;
  StatusOr<api::MmdResponse> response = service.Mmd({kMmdX, kMmdY3, std::nullopt});
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  api::Matrix pooled = kMmdX;
  pooled.insert(pooled.end(), kMmdY3.begin(), kMmdY3.end());
  const double bw = MedianPairwiseDistance(pooled);
  EXPECT_NEAR(response->bandwidth, bw, 1e-12);
  const double mmd2 = DirectMmd2(kMmdX, kMmdY3, bw);
  EXPECT_NEAR(response->mmd2_unbiased, mmd2, 1e-12);
  EXPECT_NEAR(response->mmd, std::sqrt(std::max(0.0, mmd2)), 1e-12);
}

TEST(DrcServiceStatistics, MmdOfIdenticalSamplesIsNegativeAndClampedMmd) {
  // Same sample twice: sum_{i!=j} [2k(x_i,x_j) - 2k(x_i,x_j)] = 0 for the
  // paper's form, so the estimate is exactly 0.
  DrcService service;
  StatusOr<api::MmdResponse> response = service.Mmd({kMmdX, kMmdX, 1.0});
  ASSERT_TRUE(response.ok());
  EXPECT_NEAR(response->mmd2_unbiased, 0.0, 1e-15);
  EXPECT_NEAR(response->mmd, 0.0, 1e-7);
}

TEST(DrcServiceStatistics, RadiusWithShiftAddsMmd) {
  DrcService service;
  api::RadiusRequest request;
  request.n = 34;
  request.alpha = 0.05;
  request.shift = api::ShiftSpec{kMmdX, kMmdY, 0.7};
  StatusOr<api::RadiusResponse> response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double concentration = std::sqrt(1.0 / 34) + std::sqrt(2 * std::log(20.0) / 34);
  const double shift = std::sqrt(std::max(0.0, DirectMmd2(kMmdX, kMmdY, 0.7)));
  EXPECT_GT(shift, 0);
  EXPECT_NEAR(response->concentration, concentration, 1e-12);
  EXPECT_NEAR(response->shift_mmd, shift, 1e-12);
  EXPECT_NEAR(response->epsilon, concentration + shift, 1e-12);
  // Without a bandwidth: the median heuristic over train.
  request.shift->bandwidth.reset();
  response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_NEAR(response->shift_mmd,
              std::sqrt(std::max(0.0, DirectMmd2(kMmdX, kMmdY, MedianPairwiseDistance(kMmdX)))), 1e-12);
}

// ---- errors ----------------------------------------------------------------------------

TEST(DrcServiceErrors, DimensionMismatches) {
  DrcService service;
  // Point of 3 entries against a = [1, 2].
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 2, 3}})).status(),
              StatusCode::kInvalidArgument, "/constraint/a");
  // Scenarios of 3 columns against g of 2 entries.
  ExpectError(service.Tighten(Tighten(kLinear, {{1, 2, 3}}, Method("scenario"), {{1, 2}})).status(),
              StatusCode::kInvalidArgument, "/constraint/g");
  // Ragged points: point 1 differs from point 0.
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 2}, {1}})).status(),
              StatusCode::kInvalidArgument, "/points/1");
  // svm over 2 inputs, points of 3.
  api::SvmSpec svm;
  svm.support_vectors = {{0, 0}, {1, 1}};
  svm.coefficients = {1, -1};
  ExpectError(service.Tighten(Tighten(svm, {{0, 0}}, Method("scenario"), {{1, 2, 3}})).status(),
              StatusCode::kInvalidArgument, "/constraint/support_vectors");
  // svm over 2 inputs, scenarios of 3.
  ExpectError(service.Tighten(Tighten(svm, {{0, 0, 0}}, Method("scenario"), {{1, 2}})).status(),
              StatusCode::kInvalidArgument, "/constraint/support_vectors");
  // mlp over 2 inputs, points of 3.
  api::MlpSpec mlp;
  mlp.layers = {api::LayerSpec{{{1, -1}}, {0}, "tanh"}};
  ExpectError(service.Tighten(Tighten(mlp, {{0, 0}}, Method("scenario"), {{1, 2, 3}})).status(),
              StatusCode::kInvalidArgument, "/constraint/layers/0/weights");
  // Solve: a constraint over variable 0 whose a has 2 entries.
  api::ProgramConstraintSpec wide = RobustX1(api::LinearSpec{{1, 1}, {1}, 1}, Method("scenario"));
  ExpectError(service.Solve(Solve2(ExprObjective(), {wide})).status(), StatusCode::kInvalidArgument,
              "/constraints/0/constraint/a");
}

TEST(DrcServiceErrors, ScenarioColumnsTheExpressionDoesNotUse) {
  // xi3 of these scenarios would be ignored silently.
  DrcService service;
  const api::Matrix three_columns = {{0.1, 0.2, 0.3}, {0.4, 0.5, 0.6}};
  Status status =
      service.Tighten(Tighten(api::ExpressionSpec{"x1 + xi1 + xi2"}, three_columns, Method("scenario"), {{1}}))
          .status();
  ExpectError(status, StatusCode::kInvalidArgument, "/scenarios/0");
  EXPECT_EQ(status.message(), "has 3 entries but the expression uses only xi1..xi2: each scenario must have 2 entries");
  api::ProgramConstraintSpec robust = RobustX1(api::ExpressionSpec{"x1 + xi1 - 1"}, Method("scenario"));
  robust.scenarios = {{0.1, 5}, {0.3, 5}};
  ExpectError(service.Solve(Solve2(ExprObjective(), {robust})).status(), StatusCode::kInvalidArgument,
              "/constraints/0/scenarios/0");
  // Exactly as many columns as the expression uses is fine, with x1 + xi1 + xi2
  // = 1 + max(0.3, 0.9) at x1 = 1.
  StatusOr<api::TightenResponse> fitting = service.Tighten(
      Tighten(api::ExpressionSpec{"x1 + xi1 + xi2"}, {{0.1, 0.2}, {0.4, 0.5}}, Method("scenario"), {{1}}));
  ASSERT_TRUE(fitting.ok()) << fitting.status().ToString();
  EXPECT_NEAR(fitting->points[0].scenario_value, 1.9, kTight);
}

TEST(DrcServiceErrors, ParametersWithoutAFiniteAnswerNameTheirField) {
  DrcService service;
  // A margin of 1e100 puts grid points where exp(0.1 z)
  // overflows.
  api::MethodSpec kernel = Method("kernel", 0.1);
  kernel.grid.points_per_dim = 5;
  kernel.grid.margin = 1e100;
  ExpectError(service
                  .Tighten(Tighten(api::ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, kScenarios2, kernel,
                                   {{10, 2}}))
                  .status(),
              StatusCode::kInvalidArgument, "/method/grid/margin");
  // g.xi - b overflows for a scenario, so no finite b_tightened.
  ExpectError(
      service.Tighten(Tighten(api::LinearSpec{{1, 1}, {1e150, 1}, 0}, {{1e300, 0}}, Method("scenario"), {})).status(),
      StatusCode::kInvalidArgument, "/scenarios");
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

TEST(DrcServiceErrors, MlpDimensionMatchesAndEvaluates) {
  // Sanity for the mismatch above: the same mlp with consistent sizes works,
  // C = tanh(s1 - s2), s = x + xi.
  DrcService service;
  api::MlpSpec mlp;
  mlp.layers = {api::LayerSpec{{{1, -1}}, {0.1}, "tanh"}};
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(mlp, {{0, 0}, {0.5, -0.5}}, Method("scenario"), {{0.2, 0.1}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_NEAR(response->points[0].scenario_value, std::tanh(0.7 - (-0.4) + 0.1), 1e-12);
  EXPECT_EQ(response->points[0].argmax_scenario, 1);
}

TEST(DrcServiceErrors, BadExpressionNamesPosition) {
  DrcService service;
  Status status =
      service.Tighten(Tighten(api::ExpressionSpec{"x1 + * xi1"}, {{0.0}}, Method("scenario"), {{1}})).status();
  ExpectError(status, StatusCode::kInvalidArgument, "/constraint/expr");
  EXPECT_THAT(status.message(), HasSubstr("position"));
  // An objective expression naming an uncertainty.
  api::ObjectiveSpec objective;
  objective.expr = "x1 + xi1";
  status = service.Solve(Solve2(objective, {})).status();
  ExpectError(status, StatusCode::kInvalidArgument, "/objective/expr");
  // A solve constraint expression.
  api::ProgramConstraintSpec bad;
  bad.constraint = api::ExpressionSpec{"x1 +"};
  status = service.Solve(Solve2(ExprObjective(), {bad})).status();
  ExpectError(status, StatusCode::kInvalidArgument, "/constraints/0/constraint/expr");
  EXPECT_THAT(status.message(), HasSubstr("position"));
}

TEST(DrcServiceErrors, UnknownVariableIndexInSolve) {
  DrcService service;
  api::ProgramConstraintSpec spec = RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("scenario"));
  spec.variables = {5};
  ExpectError(service.Solve(Solve2(ExprObjective(), {spec})).status(), StatusCode::kInvalidArgument,
              "/constraints/0/variables/0");
}

TEST(DrcServiceErrors, KernelWithZeroEpsilon) {
  DrcService service;
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("kernel", 0), {{1, 1}})).status(),
              StatusCode::kInvalidArgument, "/method/epsilon");
  ExpectError(
      service.Solve(Solve2(ExprObjective(), {RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("kernel", 0))})).status(),
      StatusCode::kInvalidArgument, "/constraints/0/method/epsilon");
}

TEST(DrcServiceErrors, KernelMedianHeuristicOnIdenticalScenarios) {
  // All pairwise distances are 0: no bandwidth can be chosen.
  DrcService service;
  ExpectError(service.Tighten(Tighten(api::ExpressionSpec{"x1 + xi1"}, {{0.5}, {0.5}, {0.5}}, Method("kernel", 0.1),
                                      {{0}})).status(),
              StatusCode::kInvalidArgument, "/method/bandwidth");
}

TEST(DrcServiceErrors, UnknownMethodName) {
  DrcService service;
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("wasserstein", 0.1), {})).status(),
              StatusCode::kInvalidArgument, "/method/name");
}

TEST(DrcServiceErrors, LimitsExceeded) {
  ServiceLimits limits;
  limits.max_scenarios = 2;
  limits.max_points = 1;
  limits.max_constraints = 1;
  limits.max_variables = 1;
  DrcService service(limits);
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 1}})).status(),
              StatusCode::kResourceExhausted, "/scenarios");
  ExpectError(service.Tighten(Tighten(kLinear, {{0, 0}}, Method("scenario"), {{1, 1}, {2, 2}})).status(),
              StatusCode::kResourceExhausted, "/points");
  api::ProgramConstraintSpec three = RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("scenario"));
  three.scenarios = {{0.1}, {0.2}, {0.3}};
  api::SolveRequest request = Solve2(ExprObjective(), {three});
  request.variables.dimension = 1;
  request.objective.expr = "(x1 - 2)^2";
  ExpectError(service.Solve(request).status(), StatusCode::kResourceExhausted, "/constraints/0/scenarios");
  request.constraints.push_back(three);
  ExpectError(service.Solve(request).status(), StatusCode::kResourceExhausted, "/constraints");
  ExpectError(service.Solve(Solve2(ExprObjective(), {})).status(), StatusCode::kResourceExhausted,
              "/variables/dimension");
  ExpectError(service.Mmd({kMmdX, kMmdY, 1.0}).status(), StatusCode::kResourceExhausted, "/x");
  // Within the limits the same service works.
  StatusOr<api::TightenResponse> ok = service.Tighten(Tighten(kLinear, {{0, 0}}, Method("scenario"), {{1, 1}}));
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_NEAR(ok->points[0].robust_value, 0.0, kTight);  // 1 + 2 + 0 - 3
}

}  // namespace
}  // namespace drc::operations
