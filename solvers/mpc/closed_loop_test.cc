#include "solvers/mpc/closed_loop.h"

#include <gtest/gtest.h>

#include "solvers/mpc/paper_experiment.h"

namespace drc {
namespace {

ClosedLoopSpec Paper(RobustMethodKind method, double epsilon, double lambda, int runs, int steps) {
  PaperExperiment experiment;
  experiment.method = method;
  experiment.epsilon = epsilon;
  experiment.lambda = lambda;
  experiment.runs = runs;
  experiment.steps = steps;
  experiment.seed = 5;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  EXPECT_TRUE(spec.ok());
  return *spec;
}

TEST(ClosedLoop, AggregatesByHand) {
  ClosedLoopRun a, b;
  a.satisfied.resize(2, 1);
  a.satisfied << true, false;
  a.cost = 10;
  a.solve_time_ms = {1, 3};
  b.satisfied.resize(2, 1);
  b.satisfied << true, true;
  b.cost = 20;
  b.failed_steps = 1;
  b.solve_time_ms = {2, 4};
  const ClosedLoopResult result = AggregateClosedLoop({a, b});
  EXPECT_DOUBLE_EQ(result.satisfaction, 0.75);
  // Per-run rates 0.5 and 1: standard error sqrt(0.125 / 2) = 0.25.
  EXPECT_DOUBLE_EQ(result.standard_error, 0.25);
  EXPECT_DOUBLE_EQ(result.satisfaction_by_step[0], 1);
  EXPECT_DOUBLE_EQ(result.satisfaction_by_step[1], 0.5);
  EXPECT_DOUBLE_EQ(result.mean_cost, 15);
  EXPECT_EQ(result.failed_steps, 1);
  EXPECT_DOUBLE_EQ(result.solve_time_p50_ms, 2);
  EXPECT_DOUBLE_EQ(result.solve_time_p99_ms, 4);
}

TEST(ClosedLoop, RunsAreReproducibleAndShareRandomNumbersAcrossMethods) {
  const ClosedLoopSpec scenario = Paper(RobustMethodKind::kScenario, 0, 0.1, 2, 5);
  auto first = SimulateClosedLoopRun(scenario, 1);
  auto again = SimulateClosedLoopRun(scenario, 1);
  ASSERT_TRUE(first.ok() && again.ok());
  EXPECT_EQ(first->states, again->states);
  // The same run of another method starts from the same x0 and sees the same
  // first disturbance: x(1) differs only through u(0).
  const ClosedLoopSpec gradient = Paper(RobustMethodKind::kGradient, 0.5, 0.1, 2, 5);
  auto other = SimulateClosedLoopRun(gradient, 1);
  ASSERT_TRUE(other.ok());
  const Eigen::Vector2d b(0.5, 1);
  const Eigen::Vector2d through_u =
      (other->states.row(1) - first->states.row(1)).transpose() - b * (other->inputs(0, 0) - first->inputs(0, 0));
  EXPECT_LT(through_u.norm(), 1e-12);
}

TEST(ClosedLoop, MismatchPatternShapesThePlant) {
  // One step with u fixed by the same controller: x(1) differs between the
  // diagonal and every-entry plants by lambda * (ones - I) x(0) = (0, 1) for
  // x(0) = (10, 0) and lambda = 0.1.
  ClosedLoopSpec diagonal = Paper(RobustMethodKind::kScenario, 0, 0.1, 1, 1);
  ClosedLoopSpec every_entry = diagonal;
  every_entry.mismatch_pattern = Eigen::Matrix2d::Ones();
  auto a = SimulateClosedLoopRun(diagonal, 0);
  auto b = SimulateClosedLoopRun(every_entry, 0);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(b->states(1, 0) - a->states(1, 0), 0, 1e-12);
  EXPECT_NEAR(b->states(1, 1) - a->states(1, 1), 1.0, 1e-12);
  every_entry.mismatch_pattern = Eigen::Matrix3d::Ones();
  EXPECT_EQ(SimulateClosedLoopRun(every_entry, 0).status().field(), "/plant/mismatch_pattern");
}

TEST(ClosedLoop, PlantHasItsOwnInputMatrixAndNoiseLaw) {
  // The controller is the same in all three loops, so u(0) is too; x(1)
  // differs only through the plant: by (B_p - B) u(0) for another B, and
  // for a 4x covariance the Gaussian draw is the same standard normal draw
  // scaled by 2, so the noise part of x(1) doubles.
  const ClosedLoopSpec base = Paper(RobustMethodKind::kScenario, 0, 0.1, 1, 1);
  ClosedLoopSpec other_input = base;
  other_input.plant_input = Eigen::Vector2d(0.4, 1.2);
  ClosedLoopSpec other_noise = base;
  other_noise.plant_noise = NoiseModel::Gaussian(0.4 * Eigen::Matrix2d::Identity());
  auto a = SimulateClosedLoopRun(base, 0);
  auto b = SimulateClosedLoopRun(other_input, 0);
  auto c = SimulateClosedLoopRun(other_noise, 0);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  const double u0 = a->inputs(0, 0);
  EXPECT_DOUBLE_EQ(b->inputs(0, 0), u0);
  EXPECT_DOUBLE_EQ(c->inputs(0, 0), u0);
  const Eigen::Vector2d delta = (b->states.row(1) - a->states.row(1)).transpose();
  EXPECT_LT((delta - Eigen::Vector2d(0.4 - 0.5, 1.2 - 1.0) * u0).norm(), 1e-12);
  const Eigen::Matrix2d plant = (Eigen::Matrix2d() << 1.1, 1, 0, 1.1).finished();
  const Eigen::Vector2d deterministic = plant * Eigen::Vector2d(10, 0) + Eigen::Vector2d(0.5, 1) * u0;
  const Eigen::Vector2d w_base = a->states.row(1).transpose() - deterministic;
  const Eigen::Vector2d w_other = c->states.row(1).transpose() - deterministic;
  EXPECT_GT(w_base.norm(), 1e-3);
  EXPECT_LT((w_other - 2 * w_base).norm(), 1e-12);

  other_input.plant_input = Eigen::Matrix2d::Identity();
  EXPECT_EQ(SimulateClosedLoopRun(other_input, 0).status().field(), "/plant/B");
  other_noise.plant_noise = NoiseModel::Gaussian(Eigen::Matrix3d::Identity());
  EXPECT_EQ(SimulateClosedLoopRun(other_noise, 0).status().field().rfind("/plant/noise", 0), 0u);
}

TEST(ClosedLoop, ScenarioMethodMeetsItsLevelWithoutShift) {
  // p = 0.85 with confidence 1 - beta: without mismatch the fraction of
  // satisfied steps must not fall below p beyond statistical error.
  const auto result = EvaluateClosedLoop(Paper(RobustMethodKind::kScenario, 0, 0, 20, 20));
  ASSERT_TRUE(result.ok());
  EXPECT_GE(result->satisfaction, 0.85 - 2 * result->standard_error);
  EXPECT_EQ(result->failed_steps, 0);
}

TEST(ClosedLoop, RobustMethodSatisfiesMoreUnderShiftAtAPrice) {
  const auto scenario = EvaluateClosedLoop(Paper(RobustMethodKind::kScenario, 0, 0.1, 8, 20));
  const auto gradient = EvaluateClosedLoop(Paper(RobustMethodKind::kGradient, 1.0, 0.1, 8, 20));
  ASSERT_TRUE(scenario.ok() && gradient.ok());
  EXPECT_GT(gradient->satisfaction, scenario->satisfaction);
  EXPECT_GT(gradient->mean_cost, scenario->mean_cost);
}

}  // namespace
}  // namespace drc
