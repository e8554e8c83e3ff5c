// P-exp and P-box against their reference optima (Ipopt tol
// 1e-11, bound_relax_factor 0, computed outside drc by other Ipopt-based
// implementations of the problems), on both backends; and the gradient and
// kernel variants of P-exp, which have no outside reference, solved by the
// SQP and by Ipopt, each the other's check.
#include "bench/benchmark_problems.h"

#include "solvers/constraints/linear_constraint.h"

#include <cmath>
#include <cstdio>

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

/// The backend chosen explicitly (not kAuto, whose Ipopt fallback would
/// hide an SQP failure).
SolverOptions Tight(SolverChoice solver = SolverChoice::kIpopt, double tolerance = 1e-11) {
  SolverOptions options;
  options.solver = solver;
  options.tolerance = tolerance;
  // Agreement, not speed: Ipopt's Kernel DRC solve (0.8 s alone) passed the
  // default 10 s under a loaded test run.
  options.time_limit_s = 120;
  return options;
}

ScenarioProgramResult Solve(BenchmarkConstraint constraint, const SolverOptions& options = Tight(),
                            const RobustMethod& method = RobustMethod{}) {
  StatusOr<ScenarioProgram> program = BuildBenchmarkProgram(Data(), constraint, method);
  EXPECT_TRUE(program.ok()) << program.status().ToString();
  NlpBackend backend;
  ScenarioProgramResult result;
  const Status status = SolveScenarioProgram(*program, options, &backend, &result);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return result;
}

RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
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

// The SQP at the brief's tolerance 1e-10 reaches the same references.
TEST(BenchmarkProblems, SqpReachesBothReferenceOptima) {
  const SolverOptions sqp = Tight(SolverChoice::kSqp, 1e-10);
  const ScenarioProgramResult exp = Solve(BenchmarkConstraint::kExp, sqp);
  EXPECT_EQ(exp.solver, "sqp");
  EXPECT_EQ(exp.status, SolveStatus::kOptimal) << exp.backend_status;
  EXPECT_NEAR(exp.objective, kPExpOptimum, 1e-6);
  for (const ProgramConstraintReport& report : exp.constraints) EXPECT_TRUE(report.satisfied);
  const ScenarioProgramResult box = Solve(BenchmarkConstraint::kBox, sqp);
  EXPECT_EQ(box.solver, "sqp");
  EXPECT_EQ(box.status, SolveStatus::kOptimal) << box.backend_status;
  EXPECT_NEAR(box.objective, kPBoxOptimum, 1e-6);
}

// Every variant on both backends at tolerance 1e-10: the optima agree in
// objective (relative) and x to 1e-6.
TEST(BenchmarkProblems, BothBackendsAgreeOnEveryVariant) {
  struct Variant {
    const char* name;
    BenchmarkConstraint constraint;
    RobustMethod method;
  };
  const Variant variants[] = {
      {"P-exp scenario", BenchmarkConstraint::kExp, RobustMethod{}},
      {"P-box scenario", BenchmarkConstraint::kBox, RobustMethod{}},
      {"P-exp gradient", BenchmarkConstraint::kExp, Method(RobustMethodKind::kGradient, 0.1)},
      {"P-exp kernel", BenchmarkConstraint::kExp, Method(RobustMethodKind::kKernel, 0.1)},
  };
  for (const Variant& variant : variants) {
    SCOPED_TRACE(variant.name);
    const ScenarioProgramResult sqp = Solve(variant.constraint, Tight(SolverChoice::kSqp, 1e-10), variant.method);
    const ScenarioProgramResult ipopt = Solve(variant.constraint, Tight(SolverChoice::kIpopt, 1e-10), variant.method);
    ASSERT_EQ(sqp.status, SolveStatus::kOptimal) << sqp.backend_status;
    ASSERT_EQ(ipopt.status, SolveStatus::kOptimal) << ipopt.backend_status;
    EXPECT_EQ(sqp.solver, "sqp");
    EXPECT_EQ(ipopt.solver, "ipopt");
    EXPECT_NEAR(sqp.objective, ipopt.objective, 1e-6 * std::abs(ipopt.objective));
    ASSERT_EQ(sqp.x.size(), ipopt.x.size());
    EXPECT_NEAR((sqp.x - ipopt.x).cwiseAbs().maxCoeff(), 0, 1e-6);
    std::printf("%s: objective %.12f, |sqp - ipopt| %.2e in objective, %.2e in x; %d vs %d iterations\n",
                variant.name, ipopt.objective, std::abs(sqp.objective - ipopt.objective),
                (sqp.x - ipopt.x).cwiseAbs().maxCoeff(), sqp.iterations, ipopt.iterations);
  }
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
