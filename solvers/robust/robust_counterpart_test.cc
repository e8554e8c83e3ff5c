#include "solvers/robust/robust_counterpart.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/constraints/svm_constraint.h"
#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/robust/kernel_majorant.h"

namespace drc {
namespace {

std::shared_ptr<const UncertainConstraint> Expression(const std::string& text, int n, int m) {
  auto built = ExpressionConstraint::Create(text, n, m);
  EXPECT_TRUE(built.ok()) << built.status().ToString();
  return std::move(*built);
}

Eigen::MatrixXd RandomScenarios(int count, int dimension, double scale, unsigned seed) {
  std::mt19937 engine(seed);
  std::normal_distribution<double> normal(0, scale);
  Eigen::MatrixXd scenarios(count, dimension);
  for (int j = 0; j < count; ++j) {
    for (int k = 0; k < dimension; ++k) scenarios(j, k) = normal(engine);
  }
  return scenarios;
}

RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
}

TEST(RobustCounterpart, ScenarioMaxOfAbsConstraintByHand) {
  Eigen::MatrixXd scenarios(3, 2);
  scenarios << 0.1, -0.5, 0.0, 0.4, -0.2, 0.2;
  auto counterpart = RobustCounterpart::Create(Expression("abs(x2 + xi2) - 3", 2, 2), scenarios,
                                               Method(RobustMethodKind::kScenario, 0));
  ASSERT_TRUE(counterpart.ok());
  auto at = counterpart->Evaluate(Eigen::Vector2d(5, 2.5));
  ASSERT_TRUE(at.ok());
  // |2.5 - 0.5|, |2.5 + 0.4|, |2.5 + 0.2|: the largest is 2.9 at scenario 1.
  EXPECT_NEAR(at->scenario_value, 2.9 - 3, 1e-14);
  EXPECT_EQ(at->argmax_scenario, 1);
  EXPECT_NEAR(at->gradient[1], 1, 1e-14);
  EXPECT_EQ(at->regularizer, 0);
}

TEST(RobustCounterpart, GradientRegularizerOfExpConstraintByHand) {
  const Eigen::MatrixXd scenarios = RandomScenarios(20, 2, 0.3, 7);
  const double epsilon = 0.25;
  auto counterpart = RobustCounterpart::Create(Expression("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2),
                                               scenarios, Method(RobustMethodKind::kGradient, epsilon));
  ASSERT_TRUE(counterpart.ok());
  const Eigen::Vector2d x(8, -1);
  auto at = counterpart->Evaluate(x);
  ASSERT_TRUE(at.ok());
  double scenario_max = -1e300, norm_max = 0;
  for (int j = 0; j < scenarios.rows(); ++j) {
    const double e = std::exp(0.1 * (x[0] + scenarios(j, 0)));
    scenario_max = std::max(scenario_max, -5 + e - x[1] - scenarios(j, 1));
    norm_max = std::max(norm_max, std::hypot(0.1 * e, 1.0));
  }
  EXPECT_NEAR(at->scenario_value, scenario_max, 1e-12);
  EXPECT_NEAR(at->regularizer, epsilon * norm_max, 1e-12);
  EXPECT_NEAR(at->robust_value, scenario_max + epsilon * norm_max, 1e-12);
}

// The reported gradient of g must match finite differences of g itself.
void ExpectGradientMatchesFiniteDifferences(const RobustCounterpart& counterpart, const Eigen::VectorXd& x,
                                            double tolerance) {
  auto at = counterpart.Evaluate(x);
  ASSERT_TRUE(at.ok());
  const double step = 1e-5;
  for (int i = 0; i < x.size(); ++i) {
    Eigen::VectorXd plus = x, minus = x;
    plus[i] += step;
    minus[i] -= step;
    const double difference =
        (counterpart.Evaluate(plus)->robust_value - counterpart.Evaluate(minus)->robust_value) / (2 * step);
    EXPECT_NEAR(at->gradient[i], difference, tolerance) << "component " << i;
  }
}

TEST(RobustCounterpart, GradientMethodGradientMatchesFiniteDifferences) {
  auto counterpart = RobustCounterpart::Create(Expression("sin(x1*xi1) + x2^2*xi2 - 1", 2, 2),
                                               RandomScenarios(10, 2, 0.5, 3),
                                               Method(RobustMethodKind::kGradient, 0.3));
  ASSERT_TRUE(counterpart.ok());
  ExpectGradientMatchesFiniteDifferences(*counterpart, Eigen::Vector2d(0.7, -0.4), 1e-6);
}

TEST(RobustCounterpart, LinearClosedFormsByHand) {
  Eigen::MatrixXd scenarios(3, 2);
  scenarios << 0.5, 0.1, -0.2, 0.3, 0.1, -0.4;
  const Eigen::Vector2d g(1, -2);
  auto linear = LinearConstraint::Create(Eigen::Vector2d(1, 1), g, 2);
  ASSERT_TRUE(linear.ok());
  std::shared_ptr<const UncertainConstraint> shared = std::move(*linear);
  // max_j g.xi_j = max(0.3, -0.8, 0.9) = 0.9.
  auto scenario = RobustCounterpart::Create(shared, scenarios, Method(RobustMethodKind::kScenario, 0));
  ASSERT_TRUE(scenario.ok());
  EXPECT_NEAR(scenario->linear_closed_form()->b_tightened, 2 - 0.9, 1e-14);
  auto gradient = RobustCounterpart::Create(shared, scenarios, Method(RobustMethodKind::kGradient, 0.1));
  ASSERT_TRUE(gradient.ok());
  EXPECT_NEAR(gradient->linear_closed_form()->b_tightened, 2 - 0.9 - 0.1 * std::sqrt(5.0), 1e-14);
}

TEST(RobustCounterpart, RkhsNormOfSvmByHand) {
  Eigen::MatrixXd support(2, 2);
  support << 0, 0, 1, 1;
  const double gamma = 0.5;
  auto svm = SvmConstraint::Create(support, Eigen::Vector2d(1.5, -0.5), 0.2, gamma);
  ASSERT_TRUE(svm.ok());
  auto counterpart = RobustCounterpart::Create(std::move(*svm), RandomScenarios(5, 2, 0.1, 1),
                                               Method(RobustMethodKind::kRkhsNorm, 0.3));
  ASSERT_TRUE(counterpart.ok());
  // ||C||_H^2 = c1^2 + c2^2 + 2 c1 c2 exp(-gamma * ||s1 - s2||^2), ||s1 - s2||^2 = 2.
  const double norm = std::sqrt(1.5 * 1.5 + 0.25 + 2 * 1.5 * -0.5 * std::exp(-gamma * 2));
  auto at = counterpart->Evaluate(Eigen::Vector2d(0.3, 0.1));
  ASSERT_TRUE(at.ok());
  EXPECT_NEAR(at->regularizer, 0.3 * norm, 1e-12);
}

TEST(RobustCounterpart, RkhsNormNeedsAnSvm) {
  auto counterpart = RobustCounterpart::Create(Expression("x1 + xi1", 1, 1), RandomScenarios(3, 1, 1, 2),
                                               Method(RobustMethodKind::kRkhsNorm, 0.3));
  ASSERT_FALSE(counterpart.ok());
  EXPECT_EQ(counterpart.status().field(), "/method/name");
}

TEST(RobustCounterpart, KernelCertificateVerifiesIndependently) {
  const Eigen::MatrixXd scenarios = RandomScenarios(15, 2, 0.3, 11);
  auto constraint = Expression("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
  auto counterpart = RobustCounterpart::Create(constraint, scenarios, Method(RobustMethodKind::kKernel, 0.2));
  ASSERT_TRUE(counterpart.ok()) << counterpart.status().ToString();
  const Eigen::Vector2d x(10, 1);
  auto at = counterpart->Evaluate(x);
  ASSERT_TRUE(at.ok());
  ASSERT_TRUE(at->certificate.has_value());
  EXPECT_EQ(at->kernel_status, SolveStatus::kOptimal);
  // h majorizes C on the support points, so at the scenarios h >= C: the
  // robust value cannot be below the scenario value.
  EXPECT_GE(at->robust_value, at->scenario_value - 1e-7);
  auto check = VerifyKernelCertificate(*at->certificate, counterpart->ConstraintAtSupport(x));
  ASSERT_TRUE(check.ok());
  EXPECT_TRUE(check->majorizes) << check->max_shortfall;
  EXPECT_NEAR(check->certified_value, at->robust_value, 1e-6);
  EXPECT_NEAR(check->rkhs_norm, at->certificate->rkhs_norm, 1e-9);
  EXPECT_EQ(check->certifies_satisfied, at->robust_value <= 1e-6);
  // The median heuristic was used: the bandwidth is the median pairwise distance.
  EXPECT_NEAR(at->certificate->bandwidth, *MedianHeuristicBandwidth(scenarios), 1e-14);
}

TEST(RobustCounterpart, KernelCertificateRejectsATamperedMajorant) {
  const Eigen::MatrixXd scenarios = RandomScenarios(10, 1, 0.5, 5);
  auto counterpart = RobustCounterpart::Create(Expression("x1*xi1^2 - 1", 1, 1), scenarios,
                                               Method(RobustMethodKind::kKernel, 0.1));
  ASSERT_TRUE(counterpart.ok());
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 0.8);
  auto at = counterpart->Evaluate(x);
  ASSERT_TRUE(at.ok());
  KernelCertificate tampered = *at->certificate;
  tampered.f0 -= 0.05;
  auto check = VerifyKernelCertificate(tampered, counterpart->ConstraintAtSupport(x));
  ASSERT_TRUE(check.ok());
  EXPECT_FALSE(check->majorizes);
}

TEST(RobustCounterpart, KernelValueGrowsWithEpsilonAndEnvelopeGradientIsExact) {
  const Eigen::MatrixXd scenarios = RandomScenarios(12, 2, 0.3, 9);
  auto constraint = Expression("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
  double previous = -1e300;
  for (double epsilon : {0.05, 0.1, 0.2, 0.4}) {
    auto counterpart = RobustCounterpart::Create(constraint, scenarios, Method(RobustMethodKind::kKernel, epsilon));
    ASSERT_TRUE(counterpart.ok());
    auto at = counterpart->Evaluate(Eigen::Vector2d(9, 0.5));
    ASSERT_TRUE(at.ok());
    EXPECT_GT(at->robust_value, previous);
    previous = at->robust_value;
  }
  auto counterpart = RobustCounterpart::Create(constraint, scenarios, Method(RobustMethodKind::kKernel, 0.2));
  ExpectGradientMatchesFiniteDifferences(*counterpart, Eigen::Vector2d(9, 0.5), 1e-4);
}

TEST(RobustCounterpart, KernelOfLinearConstraintIsAClosedFormShift) {
  const Eigen::MatrixXd scenarios = RandomScenarios(10, 2, 0.3, 4);
  auto linear = LinearConstraint::Create(Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 1), 3);
  ASSERT_TRUE(linear.ok());
  auto counterpart =
      RobustCounterpart::Create(std::move(*linear), scenarios, Method(RobustMethodKind::kKernel, 0.1));
  ASSERT_TRUE(counterpart.ok());
  const double b_tightened = counterpart->linear_closed_form()->b_tightened;
  // g(x) = a.x - b', so evaluating at any x must agree with the closed form.
  auto at = counterpart->Evaluate(Eigen::Vector2d(4, 1.5));
  ASSERT_TRUE(at.ok());
  EXPECT_NEAR(at->robust_value, 1.5 - b_tightened, 1e-6);
  EXPECT_LT(b_tightened, 3 - scenarios.col(1).maxCoeff());  // tighter than the scenario approach
}

TEST(RobustCounterpart, RejectsBadScenariosAndMethods) {
  auto constraint = Expression("x1 + xi1 + xi2", 1, 2);
  EXPECT_EQ(RobustCounterpart::Create(constraint, Eigen::MatrixXd(0, 2), RobustMethod{}).status().field(),
            "/scenarios");
  EXPECT_EQ(RobustCounterpart::Create(constraint, Eigen::MatrixXd::Zero(3, 1), RobustMethod{}).status().field(),
            "/scenarios");
  EXPECT_EQ(RobustCounterpart::Create(constraint, RandomScenarios(3, 2, 1, 1), Method(RobustMethodKind::kKernel, 0))
                .status()
                .field(),
            "/method/epsilon");
  EXPECT_EQ(RobustCounterpart::Create(constraint, RandomScenarios(3, 2, 1, 1),
                                      Method(RobustMethodKind::kGradient, -1))
                .status()
                .field(),
            "/method/epsilon");
  // One distinct scenario: no median heuristic bandwidth.
  EXPECT_EQ(RobustCounterpart::Create(constraint, Eigen::MatrixXd::Zero(2, 2), Method(RobustMethodKind::kKernel, 0.1))
                .status()
                .field(),
            "/method/bandwidth");
}

TEST(KernelMajorant, AnUnfinishedSolveAnswersTheConstantMajorant) {
  // No iteration allowed (the SQP solves this conic program in one, Ipopt
  // needs more) cannot reach the optimum; the answer is then h = max_s c_s
  // with alpha = 0, which majorizes every c_s and costs max_s c_s (tau = 0).
  Eigen::MatrixXd scenarios(4, 1);
  scenarios << -0.3, -0.1, 0.2, 0.4;
  RobustMethod method;
  method.kind = RobustMethodKind::kKernel;
  method.epsilon = 0.1;
  method.grid.points_per_dim = 5;
  StatusOr<KernelBasis> basis = KernelBasis::Create(scenarios, method);
  ASSERT_TRUE(basis.ok()) << basis.status().ToString();
  Eigen::VectorXd values(basis->support_points.rows());
  for (Eigen::Index s = 0; s < values.size(); ++s) values[s] = std::sin(3 * basis->support_points(s, 0));
  Eigen::Index largest = 0;
  const double maximum = values.maxCoeff(&largest);
  NlpBackend solver;
  KernelMajorantSolution unfinished;
  ASSERT_TRUE(SolveKernelMajorant(*basis, values, &solver, &unfinished, /*max_iterations=*/0).ok());
  EXPECT_EQ(unfinished.status, SolveStatus::kIterationLimit);
  EXPECT_EQ(unfinished.value, maximum);
  EXPECT_EQ(unfinished.f0, maximum);
  EXPECT_EQ(unfinished.alpha, Eigen::VectorXd::Zero(4));
  EXPECT_EQ(unfinished.rkhs_norm, 0);
  EXPECT_EQ(unfinished.support_multipliers[largest], 1);
  EXPECT_EQ(unfinished.support_multipliers.sum(), 1);
  // The finished solve is no larger: the constant majorant is feasible.
  KernelMajorantSolution finished;
  ASSERT_TRUE(SolveKernelMajorant(*basis, values, &solver, &finished).ok());
  EXPECT_EQ(finished.status, SolveStatus::kOptimal);
  EXPECT_LE(finished.value, maximum + 1e-9);
}

}  // namespace
}  // namespace drc
