// P-exp and P-box against their reference optima (Ipopt tol
// 1e-11, bound_relax_factor 0, computed outside drc by other Ipopt-based implementations of the problems).
#include "bench/benchmark_problems.h"

#include "solvers/constraints/linear_constraint.h"

#include <gtest/gtest.h>

namespace drc::bench {
namespace {

constexpr double kPExpOptimum = 276.558784802708;
constexpr double kPBoxOptimum = 265.743855221057;

BenchmarkData Data() {
  StatusOr<BenchmarkData> data = LoadBenchmarkData(DefaultBenchmarkPath());
  EXPECT_TRUE(data.ok()) << data.status().ToString();
  return *data;
}

SolverOptions Tight() {
  SolverOptions options;
  options.solver = SolverChoice::kIpopt;
  options.tolerance = 1e-11;
  return options;
}

ScenarioProgramResult Solve(BenchmarkConstraint constraint) {
  StatusOr<ScenarioProgram> program = BuildBenchmarkProgram(Data(), constraint, RobustMethod{});
  EXPECT_TRUE(program.ok()) << program.status().ToString();
  NlpBackend backend;
  ScenarioProgramResult result;
  const Status status = SolveScenarioProgram(*program, Tight(), &backend, &result);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return result;
}

TEST(BenchmarkProblems, PExpReachesReferenceOptimum) {
  const ScenarioProgramResult result = Solve(BenchmarkConstraint::kExp);
  EXPECT_EQ(result.status, SolveStatus::kOptimal) << result.backend_status;
  EXPECT_NEAR(result.objective, kPExpOptimum, 1e-6);
  for (const ProgramConstraintReport& report : result.constraints) EXPECT_TRUE(report.satisfied);
}

TEST(BenchmarkProblems, PBoxReachesReferenceOptimum) {
  const ScenarioProgramResult result = Solve(BenchmarkConstraint::kBox);
  EXPECT_EQ(result.status, SolveStatus::kOptimal) << result.backend_status;
  EXPECT_NEAR(result.objective, kPBoxOptimum, 1e-6);
}

TEST(BenchmarkProblems, LinearClosedFormGivesTheSharedBox) {
  const BenchmarkData data = Data();
  // The box's edges are -3 - min e2 and 3 - max e2.
  EXPECT_NEAR(data.box_upper, 3 - data.scenarios.col(1).maxCoeff(), 1e-12);
  for (double sign : {1.0, -1.0}) {
    auto half = LinearConstraint::Create(Eigen::Vector2d(0, sign), Eigen::Vector2d(0, sign), 3);
    ASSERT_TRUE(half.ok());
    StatusOr<RobustCounterpart> counterpart =
        RobustCounterpart::Create(std::move(*half), data.scenarios, RobustMethod{});
    ASSERT_TRUE(counterpart.ok());
    const LinearTighteningResult* closed = counterpart->linear_closed_form();
    ASSERT_NE(closed, nullptr);
    EXPECT_NEAR(closed->b_tightened, sign > 0 ? data.box_upper : -data.box_lower, 1e-10);
  }
}

}  // namespace
}  // namespace drc::bench
