// Tests of DrcService::Solve on the request model (no JSON): scenario programs
// with robust, plain and bound constraints, checked against optima worked out
// by hand or against the tightening the same constraint gets alone.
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

// ---- solve -------------------------------------------------------------------------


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

TEST(DrcServiceSolve, TheChosenBackendAnswersAndSaysSo) {
  DrcService service;
  api::ProgramConstraintSpec disk;
  disk.constraint = api::ExpressionSpec{"x1^2 + x2^2 - 1"};
  for (const char* solver : {"ipopt", "sqp"}) {
    SCOPED_TRACE(solver);
    api::SolveRequest request = Solve2(ExprObjective(), {disk});
    request.options.solver = solver;
    StatusOr<api::SolveResponse> response = service.Solve(request);
    ExpectOptimum(response, 2 / std::sqrt(5.0), 1 / std::sqrt(5.0));
    if (!response.ok()) continue;
    EXPECT_EQ(response->solver, solver);
    EXPECT_LE(response->kkt_residual, request.options.tolerance);
    EXPECT_GT(response->iterations, 0);
  }
  // The default: the SQP, or Ipopt after it; either way the reply says which.
  StatusOr<api::SolveResponse> automatic = service.Solve(Solve2(ExprObjective(), {disk}));
  ASSERT_TRUE(automatic.ok()) << automatic.status().ToString();
  EXPECT_THAT(automatic->solver, testing::AnyOf("sqp", "ipopt"));
}

TEST(DrcServiceSolve, AnUnknownBackendFailsAtOptionsSolver) {
  DrcService service;
  api::SolveRequest request = Solve2(ExprObjective(), {});
  request.options.solver = "knitro";
  StatusOr<api::SolveResponse> response = service.Solve(request);
  ASSERT_FALSE(response.ok());
  EXPECT_EQ(response.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(response.status().field(), "/options/solver");
  request.options.solver = "auto";
  request.options.real_time_iterations = 101;  // past the decoder's range, built in memory
  response = service.Solve(request);
  ASSERT_FALSE(response.ok());
  EXPECT_EQ(response.status().field(), "/options");
  EXPECT_THAT(response.status().message(), testing::HasSubstr("real_time_iterations"));
}


}  // namespace
}  // namespace drc::operations
