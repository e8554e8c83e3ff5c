#include "solvers/mpc/dare.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <random>

#include "solvers/mpc/lti_system.h"

namespace drc {
namespace {

Eigen::MatrixXd Matrix(int rows, int cols, std::initializer_list<double> values) {
  Eigen::MatrixXd matrix(rows, cols);
  auto it = values.begin();
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) matrix(i, j) = *it++;
  }
  return matrix;
}

double SpectralRadius(const Eigen::MatrixXd& matrix) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(matrix, false).eigenvalues().cwiseAbs().maxCoeff();
}

// Plain Riccati value iteration P <- A'PA - A'PB (R + B'PB)^-1 B'PA + Q from
// P = Q, an independent (linearly converging) reference for the doubling.
Eigen::MatrixXd ValueIteration(const LtiSystem& system, const QuadraticCost& cost) {
  const Eigen::MatrixXd& A = system.A;
  const Eigen::MatrixXd& B = system.B;
  Eigen::MatrixXd P = cost.Q;
  for (int k = 0; k < 1000000; ++k) {
    const Eigen::MatrixXd gain = (cost.R + B.transpose() * P * B).inverse() * (B.transpose() * P * A);
    Eigen::MatrixXd next = A.transpose() * P * A - (A.transpose() * P * B) * gain + cost.Q;
    next = 0.5 * (next + next.transpose()).eval();
    const double change = (next - P).norm();
    P = next;
    if (change <= 1e-15 * P.norm()) break;
  }
  return P;
}

TEST(SolveDare, DoubleIntegratorMatchesReference) {
  const LtiSystem system{Matrix(2, 2, {1, 1, 0, 1}), Matrix(2, 1, {0.5, 1})};
  const QuadraticCost cost{Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1)};
  const StatusOr<DareSolution> solution = SolveDare(system, cost);
  ASSERT_TRUE(solution.ok()) << solution.status().ToString();
  const Eigen::MatrixXd expected =
      Matrix(2, 2, {2.3671014909478783, 1.118033988749895, 1.118033988749895, 2.5874829273253326});
  EXPECT_LT((solution->P - expected).cwiseAbs().maxCoeff(), 1e-9) << solution->P;
  // u = K x: K = -(R + B'PB)^-1 B'PA, and the closed loop is A + B K.
  const Eigen::MatrixXd& P = solution->P;
  const Eigen::MatrixXd gain = -(cost.R + system.B.transpose() * P * system.B).inverse() *
                               (system.B.transpose() * P * system.A);
  EXPECT_LT((solution->K - gain).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((solution->closed_loop - (system.A + system.B * solution->K)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(solution->spectral_radius, 1.0);
  EXPECT_NEAR(solution->spectral_radius, SpectralRadius(solution->closed_loop), 1e-14);
  EXPECT_LT(solution->residual, 1e-12);
  EXPECT_GT(solution->iterations, 0);
  EXPECT_LE(solution->iterations, 20);
  EXPECT_EQ(P, P.transpose());
}

// Scalar DARE: p = a^2 p - a^2 b^2 p^2 / (r + b^2 p) + q. Multiplying by
// (r + b^2 p) gives b^2 p^2 - (a^2 r - r + b^2 q) p - q r = 0, whose
// positive root is the stabilizing solution.
TEST(SolveDare, ScalarMatchesClosedForm) {
  struct Case {
    double a, b, q, r;
  };
  for (const Case& c : {Case{2.0, 1.0, 1.0, 1.0}, Case{0.5, 1.0, 1.0, 1.0}, Case{-1.5, 0.3, 2.0, 0.1},
                        Case{1.0, -2.0, 0.5, 3.0}, Case{0.0, 1.0, 1.0, 1.0}, Case{10.0, 1.0, 1e-3, 1e2},
                        Case{1e4, 1.0, 1.0, 1.0}}) {
    const LtiSystem system{Matrix(1, 1, {c.a}), Matrix(1, 1, {c.b})};
    const QuadraticCost cost{Matrix(1, 1, {c.q}), Matrix(1, 1, {c.r})};
    const StatusOr<DareSolution> solution = SolveDare(system, cost);
    ASSERT_TRUE(solution.ok()) << solution.status().ToString();
    const double linear = c.a * c.a * c.r - c.r + c.b * c.b * c.q;
    const double p = (linear + std::sqrt(linear * linear + 4 * c.b * c.b * c.q * c.r)) / (2 * c.b * c.b);
    EXPECT_NEAR(solution->P(0, 0), p, 1e-12 * p) << "a = " << c.a;
    const double k = -c.a * c.b * p / (c.r + c.b * c.b * p);
    EXPECT_NEAR(solution->K(0, 0), k, 1e-12 * (1 + std::abs(k)));
    EXPECT_NEAR(solution->spectral_radius, std::abs(c.a + c.b * k), 1e-12);
    EXPECT_LT(solution->spectral_radius, 1.0);
  }
}

TEST(SolveDare, RandomSystemMatchesValueIteration) {
  std::mt19937_64 engine(20240611);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  auto random_matrix = [&](int rows, int cols) {
    Eigen::MatrixXd matrix(rows, cols);
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) matrix(i, j) = uniform(engine);
    }
    return matrix;
  };
  LtiSystem system{random_matrix(4, 4), random_matrix(4, 2)};
  // Open-loop unstable, so the gain has real work to do.
  system.A *= 1.3 / SpectralRadius(system.A);
  const Eigen::MatrixXd q_root = random_matrix(4, 4);
  const Eigen::MatrixXd r_root = random_matrix(2, 2);
  const QuadraticCost cost{q_root * q_root.transpose() + 0.1 * Eigen::MatrixXd::Identity(4, 4),
                           r_root * r_root.transpose() + 0.5 * Eigen::MatrixXd::Identity(2, 2)};
  ASSERT_GT(SpectralRadius(system.A), 1.0);

  const StatusOr<DareSolution> solution = SolveDare(system, cost);
  ASSERT_TRUE(solution.ok()) << solution.status().ToString();
  EXPECT_LT(solution->residual, 1e-10);
  EXPECT_LT(solution->spectral_radius, 1.0);
  const Eigen::MatrixXd reference = ValueIteration(system, cost);
  EXPECT_LT((solution->P - reference).norm(), 1e-9 * reference.norm()) << solution->P << "\n\n" << reference;
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(solution->P).eigenvalues().minCoeff(), 0.0);
}

TEST(SolveDare, BadlyScaledStateWeightConvergesInEveryEntry) {
  // The position weight is 1e-16 of the velocity weight, so P(0, 0) is tiny
  // next to ||P|| and a norm-only stopping test would return it unconverged
  // (about 4e-8 instead of 1). Reference: Kleinman-Newton iteration in long
  // double, each Lyapunov equation solved by doubling.
  const LtiSystem system{Matrix(2, 2, {1, 1, 0, 1}), Matrix(2, 1, {0.5, 1})};
  const QuadraticCost cost{Matrix(2, 2, {1e-8, 0, 0, 1e8}), Eigen::MatrixXd::Identity(1, 1)};
  const StatusOr<DareSolution> solution = SolveDare(system, cost);
  ASSERT_TRUE(solution.ok()) << solution.status().ToString();
  EXPECT_NEAR(solution->P(0, 0), 1.0000000100023449, 1e-7);
  EXPECT_NEAR(solution->P(0, 1), 0.50000001000117229, 1e-7);
  EXPECT_NEAR(solution->P(1, 1), 100000001.25, 1e-7 * 1e8);
  EXPECT_LT(solution->spectral_radius, 1.0);
}

TEST(SolveDare, StableSystemWithoutStateCostHasZeroSolution) {
  const LtiSystem system{Matrix(2, 2, {0.5, 0.2, 0, -0.3}), Matrix(2, 1, {1, 0})};
  const QuadraticCost cost{Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Identity(1, 1)};
  const StatusOr<DareSolution> solution = SolveDare(system, cost);
  ASSERT_TRUE(solution.ok()) << solution.status().ToString();
  EXPECT_EQ(solution->P.norm(), 0.0);
  EXPECT_EQ(solution->K.norm(), 0.0);
  EXPECT_EQ(solution->residual, 0.0);
}

void ExpectNoStabilizingSolution(const LtiSystem& system, const QuadraticCost& cost) {
  const StatusOr<DareSolution> solution = SolveDare(system, cost);
  ASSERT_FALSE(solution.ok());
  EXPECT_EQ(solution.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(solution.status().field(), "/system");
  EXPECT_NE(solution.status().message().find("stabilizable"), std::string::npos) << solution.status().message();
}

TEST(SolveDare, RejectsUnstabilizablePair) {
  // The unstable mode 2 is not reachable from the input.
  ExpectNoStabilizingSolution({Matrix(2, 2, {2, 0, 0, 0.5}), Matrix(2, 1, {0, 1})},
                              {Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1)});
  // An uncontrollable mode on the unit circle cannot be moved either.
  ExpectNoStabilizingSolution({Eigen::MatrixXd::Identity(2, 2), Matrix(2, 1, {1, 0})},
                              {Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1)});
}

TEST(SolveDare, RejectsUndetectableUnstableMode) {
  // Q = 0 never penalizes the unstable state, so the minimal solution P = 0
  // leaves it unstable.
  ExpectNoStabilizingSolution({Matrix(1, 1, {2}), Matrix(1, 1, {1})},
                              {Matrix(1, 1, {0}), Matrix(1, 1, {1})});
}

void ExpectInvalidAt(const LtiSystem& system, const QuadraticCost& cost, const std::string& field) {
  const StatusOr<DareSolution> solution = SolveDare(system, cost);
  ASSERT_FALSE(solution.ok()) << field;
  EXPECT_EQ(solution.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(solution.status().field(), field) << solution.status().message();
}

TEST(SolveDare, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd A = Matrix(2, 2, {1, 1, 0, 1});
  const Eigen::MatrixXd B = Matrix(2, 1, {0.5, 1});
  const QuadraticCost cost{Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1)};
  ExpectInvalidAt({Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1)}, cost, "/system/A");
  ExpectInvalidAt({Matrix(2, 3, {1, 2, 3, 4, 5, 6}), B}, cost, "/system/A");
  ExpectInvalidAt({Matrix(2, 2, {1, nan, 0, 1}), B}, cost, "/system/A");
  ExpectInvalidAt({Eigen::MatrixXd::Identity(65, 65), Eigen::MatrixXd::Ones(65, 1)}, cost, "/system/A");
  ExpectInvalidAt({A, Matrix(3, 1, {1, 2, 3})}, cost, "/system/B");
  ExpectInvalidAt({A, Eigen::MatrixXd(2, 0)}, cost, "/system/B");
  ExpectInvalidAt({A, Eigen::MatrixXd::Ones(2, 65)}, cost, "/system/B");
  ExpectInvalidAt({A, Matrix(2, 1, {1, std::numeric_limits<double>::infinity()})}, cost, "/system/B");

  const LtiSystem system{A, B};
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  ExpectInvalidAt(system, {Eigen::MatrixXd::Identity(3, 3), R}, "/cost/Q");
  ExpectInvalidAt(system, {Matrix(2, 2, {1, 0.5, 0, 1}), R}, "/cost/Q");
  ExpectInvalidAt(system, {Matrix(2, 2, {1, 0, 0, -1e-6}), R}, "/cost/Q");
  ExpectInvalidAt(system, {Matrix(2, 2, {1, nan, nan, 1}), R}, "/cost/Q");
  ExpectInvalidAt(system, {cost.Q, Eigen::MatrixXd::Identity(2, 2)}, "/cost/R");
  ExpectInvalidAt(system, {cost.Q, Matrix(1, 1, {0})}, "/cost/R");
  ExpectInvalidAt(system, {cost.Q, Matrix(1, 1, {-1})}, "/cost/R");
}

TEST(ValidateCost, AcceptsSingularStateWeightAndRoundingAsymmetry) {
  EXPECT_TRUE(ValidateCost({Matrix(2, 2, {1, 1, 1, 1}), Matrix(1, 1, {2})}, 2, 1).ok());
  EXPECT_TRUE(ValidateCost({Matrix(2, 2, {1, 0.3 + 1e-12, 0.3, 1}), Matrix(1, 1, {2})}, 2, 1).ok());
  EXPECT_FALSE(ValidateCost({Matrix(2, 2, {1, 0, 0, 1}), Matrix(2, 2, {1, 2, 2, 1})}, 2, 2).ok());
}

}  // namespace
}  // namespace drc
