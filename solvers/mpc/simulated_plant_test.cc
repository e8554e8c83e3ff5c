#include "solvers/mpc/simulated_plant.h"

#include <gtest/gtest.h>

#include "solvers/mpc/paper_experiment.h"

namespace drc {
namespace {

// The paper's plant: A = [[1, 1], [0, 1]], B = (0.5, 1), x(0) = (10, 0),
// constraint C_exp; lambda 0.1 gives A + 0.1 I.
ClosedLoopSpec PaperPlant(double noise_variance) {
  PaperExperiment experiment;
  experiment.lambda = 0.1;
  experiment.runs = 1;
  experiment.steps = 2;
  experiment.seed = 3;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  EXPECT_TRUE(spec.ok());
  spec->noise = NoiseModel::Gaussian(noise_variance * Eigen::Matrix2d::Identity());
  return *spec;
}

TEST(SimulatedPlant, WithoutNoiseItIsTheMismatchedModelByHand) {
  StatusOr<SimulatedPlant> plant = SimulatedPlant::Create(PaperPlant(0), 0);
  ASSERT_TRUE(plant.ok()) << plant.status().ToString();
  EXPECT_EQ(plant->state(), Eigen::Vector2d(10, 0));
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, -2.0);
  // Q = I, R = 1 (the paper): 100 + 4.
  EXPECT_DOUBLE_EQ(plant->StageCost(u), 104.0);
  ASSERT_TRUE(plant->Apply(u).ok());
  // (1.1 * 10 + 1 * 0 + 0.5 * -2, 1.1 * 0 + 1 * -2) = (10, -2).
  EXPECT_EQ(plant->state(), Eigen::Vector2d(10, -2));
  EXPECT_EQ(plant->step(), 1);
  // C_exp(x, 0) = -5 + exp(0.1 * 10) - (-2) = -0.2817...: met.
  EXPECT_EQ(plant->ConstraintsMet(), std::vector<bool>{true});
  ASSERT_TRUE(plant->Apply(Eigen::VectorXd::Zero(1)).ok());
  // (11 - 2, -2.2): C_exp = -5 + exp(0.9) + 2.2 = -0.3403: met.
  EXPECT_NEAR(plant->state()(0), 9.0, 1e-15);
  EXPECT_NEAR(plant->state()(1), -2.2, 1e-15);
  EXPECT_EQ(plant->Apply(Eigen::VectorXd::Zero(1)).field(), "/steps");
}

TEST(SimulatedPlant, TheNoiseDependsOnSeedAndRunAloneAndBadInputsAreNamed) {
  StatusOr<SimulatedPlant> first = SimulatedPlant::Create(PaperPlant(0.1), 0);
  StatusOr<SimulatedPlant> again = SimulatedPlant::Create(PaperPlant(0.1), 0);
  StatusOr<SimulatedPlant> other_run = SimulatedPlant::Create(PaperPlant(0.1), 1);
  ASSERT_TRUE(first.ok() && again.ok() && other_run.ok());
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 1.0);
  ASSERT_TRUE(first->Apply(u).ok() && again->Apply(u).ok() && other_run->Apply(u).ok());
  EXPECT_EQ(first->state(), again->state());
  EXPECT_GT((first->state() - other_run->state()).norm(), 1e-6);
  // The noise is that of the in-process closed loop for the same seed and run.
  ClosedLoopSpec spec = PaperPlant(0.1);
  spec.steps = 1;
  StatusOr<ClosedLoopRun> run = SimulateClosedLoopRun(spec, 0);
  ASSERT_TRUE(run.ok());
  StatusOr<SimulatedPlant> replay = SimulatedPlant::Create(spec, 0);
  ASSERT_TRUE(replay.ok());
  ASSERT_TRUE(replay->Apply(run->inputs.row(0).transpose()).ok());
  EXPECT_EQ(replay->state(), run->states.row(1).transpose());

  EXPECT_EQ(first->Apply(Eigen::VectorXd::Zero(2)).field(), "/u");
  ClosedLoopSpec bad = PaperPlant(0.1);
  bad.plant_input = Eigen::Matrix2d::Identity();
  EXPECT_EQ(SimulatedPlant::Create(bad, 0).status().field(), "/plant/B");
}

}  // namespace
}  // namespace drc
