#pragma once

// What the DrcService tests share: independent re-computations (dot
// products, Gaussian kernels, medians, the kernel certificate check), the
// request builders, and the data several test files use. Every expected
// number the tests compare with is computed here or by hand, never by the
// library under test.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "operations/drc_service.h"

namespace drc::operations {


inline constexpr double kTight = 1e-12;
inline constexpr double kSolveTol = 1e-6;

inline double Dot(const api::Vector& a, const api::Vector& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += a[i] * b[i];
  return sum;
}

inline double SquaredDistance(const api::Vector& a, const api::Vector& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sum;
}

inline double Gauss(const api::Vector& a, const api::Vector& b, double bandwidth) {
  return std::exp(-SquaredDistance(a, b) / (2 * bandwidth * bandwidth));
}

inline double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

inline double MedianPairwiseDistance(const api::Matrix& rows) {
  std::vector<double> distances;
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t j = i + 1; j < rows.size(); ++j) distances.push_back(std::sqrt(SquaredDistance(rows[i], rows[j])));
  }
  return Median(distances);
}

inline api::MethodSpec Method(const std::string& name, double epsilon = 0) {
  api::MethodSpec method;
  method.name = name;
  method.epsilon = epsilon;
  return method;
}

inline api::TightenRequest Tighten(api::ConstraintSpec constraint, api::Matrix scenarios, api::MethodSpec method,
                            api::Matrix points) {
  api::TightenRequest request;
  request.constraint = std::move(constraint);
  request.scenarios = std::move(scenarios);
  request.method = std::move(method);
  request.points = std::move(points);
  return request;
}

inline void ExpectError(const Status& status, StatusCode code, const std::string& field) {
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.code(), code) << status.ToString();
  EXPECT_EQ(status.field(), field) << status.ToString();
}

// a = [1, 2], g = [1, -1], b = 3; g.xi_j = 0.3, 1.0, -0.6, so max_j g.xi_j = 1
// at j = 1.
inline const api::LinearSpec kLinear{{1, 2}, {1, -1}, 3};
inline const api::Matrix kLinearScenarios = {{0.5, 0.2}, {-1.0, -2.0}, {0.2, 0.8}};

// Five two-dimensional scenarios for the expression and kernel tests.
inline const api::Matrix kScenarios2 = {{0.1, 0.3}, {-0.2, -0.4}, {0.3, 1.2}, {-0.5, -0.9}, {0.4, 0.05}};

// Re-checks a certificate from its numbers alone: alpha, scenarios and
// support points give the majorant that bounds C from above.
inline void CheckCertificate(const api::TightenPoint& point, const api::Matrix& scenarios, double eps,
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

inline double CLinear(const api::Vector& x, const api::Vector& xi) {
  return Dot(kLinear.a, x) + Dot(kLinear.g, xi) - kLinear.b;
}

// The kernel tightening of the linear constraint kLinear, from a point x0 != 0:
// b* = a.x0 - g(x0). Its certificate is re-checked, so b* is a valid bound.
inline double KernelLinearBound(DrcService& service, const api::MethodSpec& method) {
  StatusOr<api::TightenResponse> response = service.Tighten(Tighten(kLinear, kLinearScenarios, method, {{1, 1}}));
  EXPECT_TRUE(response.ok()) << response.status().ToString();
  if (!response.ok()) return std::nan("");
  CheckCertificate(response->points.at(0), kLinearScenarios, method.epsilon, CLinear);
  return 3.0 - response->points.at(0).robust_value;
}

inline api::ObjectiveSpec ExprObjective() {
  api::ObjectiveSpec objective;
  objective.expr = "(x1 - 2)^2 + (x2 - 1)^2";
  return objective;
}

inline api::ObjectiveSpec QuadraticObjectiveSpec() {
  api::ObjectiveSpec objective;
  // 0.5 x'(2I)x - 4 x1 - 2 x2 + 5 = (x1 - 2)^2 + (x2 - 1)^2.
  objective.quadratic = api::QuadraticObjective{{{2, 0}, {0, 2}}, {-4, -2}, 5};
  return objective;
}

inline api::SolveRequest Solve2(api::ObjectiveSpec objective, std::vector<api::ProgramConstraintSpec> constraints) {
  api::SolveRequest request;
  request.variables.dimension = 2;
  request.objective = std::move(objective);
  request.constraints = std::move(constraints);
  return request;
}

// x1 + xi1 <= 1 over {0.1}, {0.3}, on variable 0 only.
inline api::ProgramConstraintSpec RobustX1(api::ConstraintSpec constraint, api::MethodSpec method) {
  api::ProgramConstraintSpec spec;
  spec.constraint = std::move(constraint);
  spec.scenarios = {{0.1}, {0.3}};
  spec.method = std::move(method);
  spec.variables = {0};
  return spec;
}

// Samples of the MMD and radius tests.
inline const api::Matrix kMmdX = {{0.0, 0.1}, {0.5, -0.3}, {1.0, 0.2}, {-0.4, 0.6}};
inline const api::Matrix kMmdY = {{0.3, 0.4}, {1.2, 0.0}, {0.8, 0.9}, {1.5, -0.2}};
inline const api::Matrix kMmdY3 = {{0.3, 0.4}, {1.2, 0.0}, {0.8, 0.9}};

}  // namespace drc::operations
