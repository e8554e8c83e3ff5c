#include "solvers/program/scenario_program.h"

#include <cmath>

#include <gtest/gtest.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/program/constraint_blocks.h"
#include "solvers/program/scenario_nlp.h"

namespace drc {
namespace {

std::shared_ptr<const UncertainConstraint> Expression(const std::string& text, int n, int m) {
  auto built = ExpressionConstraint::Create(text, n, m);
  EXPECT_TRUE(built.ok()) << built.status().ToString();
  return std::move(*built);
}

RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
}

SolverOptions Tight() {
  SolverOptions options;
  options.tolerance = 1e-10;
  return options;
}

ScenarioProgramResult SolveOrDie(const ScenarioProgram& program, const SolverOptions& options = Tight()) {
  NlpBackend backend;
  ScenarioProgramResult result;
  const Status status = SolveScenarioProgram(program, options, &backend, &result);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return result;
}

// minimize (x1 - 2)^2 + (x2 - 1)^2 subject to a robust bound on x1.
ScenarioProgram DistanceProgram() {
  ScenarioProgram program(2);
  EXPECT_TRUE(program.SetQuadraticObjective(2 * Eigen::Matrix2d::Identity(), Eigen::Vector2d(-4, -2), 5).ok());
  return program;
}

Eigen::MatrixXd OneDimensionalScenarios() { return (Eigen::MatrixXd(2, 1) << 0.1, 0.3).finished(); }

// The uncertain constraint x1 + xi - 1 <= 0 written through the nonlinear
// path (expression) must give the closed form of the linear path.
TEST(ScenarioProgram, ScenarioAndGradientMethodsMatchClosedForms) {
  for (RobustMethodKind kind : {RobustMethodKind::kScenario, RobustMethodKind::kGradient}) {
    const double epsilon = kind == RobustMethodKind::kGradient ? 0.2 : 0;
    const double bound = 1 - 0.3 - epsilon;  // b - max xi - eps ||g||
    for (bool as_expression : {false, true}) {
      ScenarioProgram program = DistanceProgram();
      std::shared_ptr<const UncertainConstraint> constraint =
          as_expression ? Expression("x1 + xi1 - 1", 1, 1)
                        : std::shared_ptr<const UncertainConstraint>(
                              *LinearConstraint::Create(Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1), 1));
      auto counterpart = RobustCounterpart::Create(constraint, OneDimensionalScenarios(), Method(kind, epsilon));
      ASSERT_TRUE(counterpart.ok());
      ASSERT_TRUE(program.AddRobustConstraint(std::move(*counterpart), {0}).ok());
      const ScenarioProgramResult result = SolveOrDie(program);
      EXPECT_EQ(result.status, SolveStatus::kOptimal);
      EXPECT_NEAR(result.x[0], bound, 1e-7);
      EXPECT_NEAR(result.x[1], 1, 1e-7);
      EXPECT_NEAR(result.objective, (2 - bound) * (2 - bound), 1e-7);
      EXPECT_NEAR(result.constraints[0].robust_value, 0, 1e-7);
    }
  }
}

// For the kernel method the NLP's in-program majorant and a separate
// majorant solve at the optimum must agree: the constraint is active.
TEST(ScenarioProgram, KernelMethodIsActiveAtTheOptimumAndMoreConservative) {
  Eigen::MatrixXd scenarios(8, 1);
  scenarios << -0.3, -0.1, 0.0, 0.05, 0.1, 0.2, 0.25, 0.3;
  auto constraint = Expression("x1 + xi1 + 0.1*xi1^2 - 1", 1, 1);
  auto counterpart = RobustCounterpart::Create(constraint, scenarios, Method(RobustMethodKind::kKernel, 0.1));
  ASSERT_TRUE(counterpart.ok()) << counterpart.status().ToString();
  ScenarioProgram program = DistanceProgram();
  ASSERT_TRUE(program.AddRobustConstraint(std::move(*counterpart), {0}).ok());
  const ScenarioProgramResult result = SolveOrDie(program);
  ASSERT_EQ(result.status, SolveStatus::kOptimal) << result.backend_status;
  EXPECT_NEAR(result.constraints[0].robust_value, 0, 1e-5);
  // The scenario approach alone gives x1 = 1 - 0.3 - 0.009.
  EXPECT_LT(result.x[0], 1 - 0.3 - 0.009);
  EXPECT_GT(result.x[0], 0);
}

TEST(ScenarioProgram, ExpressionObjectiveWithPlainNonlinearConstraint) {
  // minimize (x1 - 2)^2 + (x2 - 1)^2 on the unit disc: x* = (2, 1)/sqrt(5).
  ScenarioProgram program(2);
  ASSERT_TRUE(program.SetObjective(Expression("(x1 - 2)^2 + (x2 - 1)^2", 2, 0)).ok());
  ASSERT_TRUE(program.AddPlainConstraint(Expression("x1^2 + x2^2 - 1", 2, 0)).ok());
  const ScenarioProgramResult result = SolveOrDie(program);
  EXPECT_EQ(result.status, SolveStatus::kOptimal);
  EXPECT_NEAR(result.x[0], 2 / std::sqrt(5.0), 1e-7);
  EXPECT_NEAR(result.x[1], 1 / std::sqrt(5.0), 1e-7);
  EXPECT_NEAR(result.objective, std::pow(std::sqrt(5.0) - 1, 2), 1e-7);
}

TEST(ScenarioProgram, PlainLinearEquality) {
  // minimize x1^2 + x2^2 with x1 + 2 x2 == 5: x* = (1, 2).
  ScenarioProgram program(2);
  ASSERT_TRUE(program.SetQuadraticObjective(2 * Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero(), 0).ok());
  ASSERT_TRUE(program.AddPlainConstraint(*LinearConstraint::CreatePlain(Eigen::Vector2d(1, 2), 5), {}, true).ok());
  const ScenarioProgramResult result = SolveOrDie(program);
  EXPECT_NEAR(result.x[0], 1, 1e-8);
  EXPECT_NEAR(result.x[1], 2, 1e-8);
}

TEST(ScenarioProgram, InfeasibleIsAStatusNotAnError) {
  ScenarioProgram program = DistanceProgram();
  ASSERT_TRUE(program.SetBounds(Eigen::Vector2d(2, -10), Eigen::Vector2d(10, 10)).ok());
  auto counterpart = RobustCounterpart::Create(Expression("x1 + xi1 - 1", 1, 1), OneDimensionalScenarios(),
                                               Method(RobustMethodKind::kScenario, 0));
  ASSERT_TRUE(program.AddRobustConstraint(std::move(*counterpart), {0}).ok());
  const ScenarioProgramResult result = SolveOrDie(program);
  EXPECT_EQ(result.status, SolveStatus::kInfeasible) << result.backend_status;
  EXPECT_FALSE(result.constraints[0].satisfied);
}

TEST(ScenarioProgram, IterationAndTimeLimitsAreStatuses) {
  ScenarioProgram program(2);
  ASSERT_TRUE(program.SetObjective(Expression("100*(x2 - x1^2)^2 + (1 - x1)^2", 2, 0)).ok());
  ASSERT_TRUE(program.SetInitialGuess(Eigen::Vector2d(-1.2, 1)).ok());
  SolverOptions options;
  options.max_iterations = 3;
  EXPECT_EQ(SolveOrDie(program, options).status, SolveStatus::kIterationLimit);
  options.max_iterations = 3000;
  options.time_limit_s = 1e-9;
  EXPECT_EQ(SolveOrDie(program, options).status, SolveStatus::kTimeLimit);
  // Without limits Rosenbrock's minimum (1, 1) is found.
  const ScenarioProgramResult result = SolveOrDie(program);
  EXPECT_NEAR(result.x[0], 1, 1e-6);
}

TEST(ScenarioProgram, PrintLevelFillsTheLogNotStdout) {
  ScenarioProgram program = DistanceProgram();
  SolverOptions options;
  options.solver = SolverChoice::kIpopt;
  options.print_level = 5;
  testing::internal::CaptureStdout();
  const ScenarioProgramResult result = SolveOrDie(program, options);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_NE(result.log.find("EXIT: Optimal Solution Found"), std::string::npos);
  EXPECT_EQ(result.solver, "ipopt");
  options.solver = SolverChoice::kAuto;
  testing::internal::CaptureStdout();
  EXPECT_NE(SolveOrDie(program, options).log, "");
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  options.print_level = 0;
  testing::internal::CaptureStdout();
  EXPECT_EQ(SolveOrDie(program, options).log, "");
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
}

TEST(ScenarioNlp, UpdatesRobustDataInPlaceAndRefusesNewStructure) {
  ScenarioProgram program = DistanceProgram();
  auto constraint = Expression("x1 + xi1 - 1", 1, 1);
  ASSERT_TRUE(program.AddRobustConstraint(*RobustCounterpart::Create(constraint, OneDimensionalScenarios(),
                                                                     RobustMethod{}),
                                          {0})
                  .ok());
  ScenarioNlp nlp(program);
  const Eigen::Vector2d w(0.5, 0);
  Eigen::VectorXd before, after;
  ASSERT_TRUE(nlp.Constraints(w, &before));
  // Same structure, new scenarios: the rows follow (x1 + xi - 1 at 0.5).
  ProgramConstraint update;
  update.variables = {0};
  update.robust = std::make_shared<const RobustCounterpart>(
      *RobustCounterpart::Create(constraint, (Eigen::MatrixXd(2, 1) << 0.2, -0.4).finished(), RobustMethod{}));
  ASSERT_TRUE(nlp.UpdateRobustConstraint(0, update).ok());
  ASSERT_TRUE(nlp.Constraints(w, &after));
  EXPECT_NEAR(after[0], -0.3, 1e-15);
  EXPECT_NEAR(after[1], -0.9, 1e-15);
  // Three scenarios would change the rows: refused, and nothing changes.
  update.robust = std::make_shared<const RobustCounterpart>(
      *RobustCounterpart::Create(constraint, Eigen::MatrixXd::Zero(3, 1), RobustMethod{}));
  EXPECT_EQ(nlp.UpdateRobustConstraint(0, update).code(), StatusCode::kInternal);
  Eigen::VectorXd unchanged;
  ASSERT_TRUE(nlp.Constraints(w, &unchanged));
  EXPECT_EQ(unchanged, after);
  EXPECT_EQ(nlp.num_constraints(), 2);
}

TEST(ScenarioNlp, SpansGiveEachConstraintsRowsAndAuxiliaries) {
  // A scenario-method constraint (2 rows, no auxiliary), then a gradient
  // one (its epigraph s: 2 scenario rows and 2 gradient-norm rows), over
  // x in R^2: w = [x1, x2, s], rows 0-1 and 2-5.
  ScenarioProgram program = DistanceProgram();
  auto constraint = Expression("x1 + xi1 - 1", 1, 1);
  for (RobustMethodKind kind : {RobustMethodKind::kScenario, RobustMethodKind::kGradient}) {
    ASSERT_TRUE(program.AddRobustConstraint(*RobustCounterpart::Create(constraint, OneDimensionalScenarios(),
                                                                       Method(kind, 0.2)),
                                            {0})
                    .ok());
  }
  ScenarioNlp nlp(program);
  ASSERT_EQ(nlp.num_variables(), 3);
  ASSERT_EQ(nlp.num_constraints(), 6);
  auto scenario = nlp.SpanOf(0), gradient = nlp.SpanOf(1);
  ASSERT_TRUE(scenario.ok() && gradient.ok());
  EXPECT_EQ(scenario->first_row, 0);
  EXPECT_EQ(scenario->num_rows, 2);
  EXPECT_EQ(scenario->num_auxiliaries, 0);
  EXPECT_EQ(gradient->first_row, 2);
  EXPECT_EQ(gradient->num_rows, 4);
  EXPECT_EQ(gradient->first_auxiliary, 2);
  EXPECT_EQ(gradient->num_auxiliaries, 1);
  EXPECT_EQ(nlp.SpanOf(2).status().code(), StatusCode::kInternal);
  EXPECT_EQ(nlp.SpanOf(-1).status().code(), StatusCode::kInternal);
}

TEST(ScenarioNlp, AKernelStartIsTheConstantMajorantOfItsVariables) {
  // x1 + xi - 1 <= 0 by Kernel DRC over x in R^2: w = [x1, x2, f0, beta
  // (4), tau]; its rows h(xi_j) + eps tau <= 0 (4), then C(x, z_s) - h(z_s)
  // <= 0 at the support points, then ||beta|| - tau <= 0.
  ScenarioProgram program = DistanceProgram();
  const Eigen::MatrixXd scenarios = (Eigen::MatrixXd(4, 1) << 0.1, 0.3, -0.2, 0.05).finished();
  StatusOr<RobustCounterpart> kernel =
      RobustCounterpart::Create(Expression("x1 + xi1 - 1", 1, 1), scenarios, Method(RobustMethodKind::kKernel, 0.1));
  ASSERT_TRUE(kernel.ok()) << kernel.status().ToString();
  const Eigen::MatrixXd support = kernel->kernel_basis()->support_points;
  ASSERT_TRUE(program.AddRobustConstraint(*kernel, {0}).ok());
  ASSERT_TRUE(program.AddRobustConstraint(*RobustCounterpart::Create(Expression("x1 + xi1 - 1", 1, 1), scenarios,
                                                                     Method(RobustMethodKind::kScenario, 0)),
                                          {0})
                  .ok());
  ScenarioNlp nlp(program);
  ASSERT_EQ(nlp.num_variables(), 2 + 6);
  const int f0 = 2, tau = 7;
  // The cold start follows the initial guess: f0 = max_s C + 1e-3, beta = 0.
  for (double x1 : {0.5, -2.0}) {
    SCOPED_TRACE(x1);
    ASSERT_TRUE(nlp.SetInitialGuess(Eigen::Vector2d(x1, 0)).ok());
    const Eigen::VectorXd w = nlp.InitialGuess();
    const double largest = x1 + support.maxCoeff() - 1;
    EXPECT_NEAR(w[f0], largest + kConstantMajorantMargin, 1e-15);
    EXPECT_EQ(w.segment(f0 + 1, 4), Eigen::VectorXd::Zero(4));
    EXPECT_EQ(w[tau], 1) << "tau keeps its start";
    // The majorant rows hold; the constraint's own rows hold exactly when
    // h + eps tau = f0 + 0.1 <= 0 (at x1 = -2), else they are off by that.
    StatusOr<double> violation = nlp.RowViolation(0, w);
    ASSERT_TRUE(violation.ok());
    EXPECT_NEAR(*violation, std::max(0.0, w[f0] + 0.1 * w[tau]), 1e-14);
  }
  // A majorant far below C: the majorant rows are off by the gap, and the
  // fit repairs them; the scenario-method constraint (index 1) has no
  // auxiliaries to fit.
  Eigen::VectorXd w = nlp.InitialGuess();
  w[f0] = -10;
  w.segment(f0 + 1, 4).setConstant(0);
  const double largest = -2.0 + support.maxCoeff() - 1;
  EXPECT_NEAR(*nlp.RowViolation(0, w), largest + 10, 1e-13);
  Eigen::VectorXd unchanged = w;
  ASSERT_TRUE(nlp.FitConstantMajorant(1, &unchanged).ok());
  EXPECT_EQ(unchanged, w);
  ASSERT_TRUE(nlp.FitConstantMajorant(0, &w).ok());
  EXPECT_EQ(*nlp.RowViolation(0, w), 0);
  EXPECT_EQ(nlp.FitConstantMajorant(2, &w).code(), StatusCode::kInternal);
  EXPECT_EQ(nlp.RowViolation(-1, w).status().code(), StatusCode::kInternal);
}

TEST(ScenarioProgram, RejectsBadDescriptions) {
  ScenarioProgram program(2);
  EXPECT_EQ(program.SetBounds(Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)).field(), "/upper/0");
  EXPECT_EQ(program.SetQuadraticObjective(Eigen::Matrix2d::Identity(), Eigen::Vector3d::Zero(), 0).field(), "/c");
  Eigen::Matrix2d asymmetric;
  asymmetric << 1, 2, 0, 1;
  EXPECT_EQ(program.SetQuadraticObjective(asymmetric, Eigen::Vector2d::Zero(), 0).field(), "/H");
  auto counterpart = RobustCounterpart::Create(Expression("x1 + xi1 - 1", 1, 1), OneDimensionalScenarios(),
                                               RobustMethod{});
  EXPECT_EQ(program.AddRobustConstraint(*counterpart, {}).field(), "/variables");
  EXPECT_EQ(program.AddRobustConstraint(*counterpart, {2}).field(), "/variables/0");
  EXPECT_EQ(program.AddPlainConstraint(Expression("x1 + xi1", 1, 1), {0}).field(), "/scenarios");
  SolverOptions options;
  options.tolerance = -1;
  NlpBackend backend;
  ScenarioProgramResult result;
  EXPECT_EQ(SolveScenarioProgram(DistanceProgram(), options, &backend, &result).field(), "/options");
}

}  // namespace
}  // namespace drc
