#include "clients/dds/plant_loop.h"

#include <gtest/gtest.h>

#include "solvers/mpc/paper_experiment.h"

namespace drc::dds_client {
namespace {

// u = -0.1 x1, "infeasible" (a fallback) at every third step, a republished
// measurement at the second; it counts its resets.
class ScriptedController : public ControllerUnderTest {
 public:
  StatusOr<ControllerAnswer> Step(const Eigen::VectorXd& x) override {
    ++steps;
    ControllerAnswer answer;
    answer.u = Eigen::VectorXd::Constant(1, -0.1 * x(0));
    answer.status = steps % 3 == 0 ? "infeasible" : "optimal";
    answer.round_trip_ms = steps;
    answer.attempts = steps == 2 ? 2 : 1;
    return answer;
  }
  Status Reset(const Eigen::VectorXd& initial_state) override {
    ++resets;
    last_reset = initial_state;
    return Status();
  }
  int steps = 0;
  int resets = 0;
  Eigen::VectorXd last_reset;
};

ClosedLoopSpec NoiselessPaperPlant(int runs, int steps) {
  PaperExperiment experiment;
  experiment.lambda = 0.1;
  experiment.runs = runs;
  experiment.steps = steps;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  EXPECT_TRUE(spec.ok());
  spec->noise = NoiseModel::Gaussian(Eigen::Matrix2d::Zero());
  return *spec;
}

TEST(PlantLoop, AppliesTheControllersInputsToTheMismatchedPlant) {
  ScriptedController controller;
  StatusOr<PlantLoopReport> report = RunPlantLoop(NoiselessPaperPlant(2, 3), controller);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_EQ(report->runs.size(), 2u);
  // By hand, x+ = [[1.1, 1], [0, 1.1]] x + (0.5, 1) u, u = -0.1 x1, x(0) = (10, 0):
  // u0 = -1, x1 = (10.5, -1); u1 = -1.05, x2 = (10.025, -2.15); u2 = -1.0025,
  // x3 = (11.0275 - 2.15 - 0.50125, -2.365 - 1.0025) = (8.37625, -3.3675).
  const ClosedLoopRun& run = report->runs[0];
  EXPECT_NEAR(run.inputs(0, 0), -1.0, 1e-12);
  EXPECT_NEAR(run.inputs(1, 0), -1.05, 1e-12);
  EXPECT_NEAR(run.states(1, 0), 10.5, 1e-12);
  EXPECT_NEAR(run.states(2, 1), -2.15, 1e-12);
  EXPECT_NEAR(run.states(3, 0), 8.37625, 1e-12);
  EXPECT_NEAR(run.states(3, 1), -3.3675, 1e-12);
  // Cost: sum of x'x + u^2 over k = 0..2.
  const double cost = (100 + 1) + (10.5 * 10.5 + 1 + 1.05 * 1.05) + (10.025 * 10.025 + 2.15 * 2.15 + 1.0025 * 1.0025);
  EXPECT_NEAR(run.cost, cost, 1e-9);
  // Both runs are the same noiseless run; the controller was reset once, to x(0).
  EXPECT_EQ(report->runs[1].states, run.states);
  EXPECT_EQ(controller.resets, 1);
  EXPECT_EQ(controller.last_reset, Eigen::Vector2d(10, 0));
  // Steps 3 and 6 were fallbacks; step 2 was republished; six round trips.
  EXPECT_EQ(report->result.failed_steps, 2);
  EXPECT_EQ(report->republished, 1);
  EXPECT_EQ(report->round_trip_ms, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // C_exp(x) = -5 + exp(0.1 x1) - x2: -1.14 at x1 and -0.125 at x2 (met),
  // -5 + exp(0.837625) + 3.3675 = +0.68 at x3 (violated).
  EXPECT_TRUE(run.satisfied(0, 0));
  EXPECT_TRUE(run.satisfied(1, 0));
  EXPECT_FALSE(run.satisfied(2, 0));
  EXPECT_NEAR(report->result.satisfaction, 2.0 / 3.0, 1e-15);
}

TEST(PlantLoop, AControllerThatCannotAnswerEndsTheLoopWithItsStatus) {
  class Unknown : public ControllerUnderTest {
   public:
    StatusOr<ControllerAnswer> Step(const Eigen::VectorXd&) override {
      return Status(StatusCode::kNotFound, "drcd answered unknown_controller");
    }
    Status Reset(const Eigen::VectorXd&) override { return Status(); }
  } unknown;
  StatusOr<PlantLoopReport> report = RunPlantLoop(NoiselessPaperPlant(1, 3), unknown);
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace drc::dds_client
