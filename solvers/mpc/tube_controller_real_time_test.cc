// Real-time iteration (SolverOptions::real_time_iterations = 1): one SQP
// iteration per step from the shifted plan, on P-exp's noiseless closed
// loop. The reference is the SQP solved to convergence (tolerance 1e-10):
// at the same nominal z(k) and measurement x(k) as the real-time step, and
// the whole converged loop. The first steps start cold (no plan), where one
// iteration is not feasible and the controller falls back to v = K z; that
// moves the real-time loop's states away from the converged loop's, so the
// per-step bound is against the same-state solve, and the loops only meet
// again as both settle at the origin.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solvers/mpc/tube_controller.h"
#include "solvers/mpc/tube_controller_test_support.h"

namespace drc {
namespace {

constexpr int kLoopSteps = 20;
/// Steps at the start that may fall back: at k = 0 and 1 the one iterate
/// (from no plan, then from the fallback's plan) is infeasible (measured
/// kkt_residual 2.0, then 0.04-0.06). From k = 2 every iterate is applied:
/// k = 2 ends iteration_limit (kkt 2e-9 to 6e-9), the later ones optimal.
constexpr int kSettlingSteps = 2;

struct LoopCase {
  const char* name;
  RobustMethodKind kind;
  double epsilon;
  bool mismatch;  ///< plant A + 0.1 I instead of the model's A
  /// How far a settled real-time input may be from the converged solve at
  /// the same state (measured: see the instantiation).
  double input_bound;
  /// How far the real-time loop's last input may be from the converged
  /// loop's last input (measured: see the instantiation).
  double final_loop_bound;
};

void PrintTo(const LoopCase& loop, std::ostream* out) { *out << loop.name; }

struct LoopRun {
  std::vector<ControlStep> steps;
  std::vector<Eigen::Vector2d> states;
};

TubeControllerSpec LoopSpec(const LoopCase& loop, int real_time_iterations) {
  TubeControllerSpec spec = testing_support::DoubleIntegrator(testing_support::Method(loop.kind, loop.epsilon));
  spec.input_lower = Eigen::VectorXd::Constant(1, -10);
  spec.input_upper = Eigen::VectorXd::Constant(1, 10);
  spec.stationary = true;
  spec.options.solver = SolverChoice::kSqp;
  spec.options.real_time_iterations = real_time_iterations;
  return spec;
}

std::unique_ptr<TubeController> Controller(const TubeControllerSpec& spec) {
  auto controller = TubeController::Create(spec, *ErrorScenarios::FromSamples(testing_support::SharedScenarios()));
  EXPECT_TRUE(controller.ok()) << controller.status().ToString();
  return controller.ok() ? std::move(*controller) : nullptr;
}

LoopRun RunLoop(const LoopCase& loop, int real_time_iterations) {
  const TubeControllerSpec spec = LoopSpec(loop, real_time_iterations);
  LoopRun run;
  std::unique_ptr<TubeController> controller = Controller(spec);
  if (controller == nullptr) return run;
  const Eigen::Matrix2d plant = spec.system.A + (loop.mismatch ? 0.1 : 0.0) * Eigen::Matrix2d::Identity();
  const Eigen::Vector2d B = spec.system.B;
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < kLoopSteps; ++k) {
    StatusOr<ControlStep> step = controller->Step(x);
    EXPECT_TRUE(step.ok()) << step.status().ToString();
    if (!step.ok()) break;
    run.states.push_back(x);
    run.steps.push_back(*step);
    x = plant * x + B * step->u[0];
  }
  return run;
}

class RealTimeIteration : public ::testing::TestWithParam<LoopCase> {};

TEST_P(RealTimeIteration, OneIterationPerStepTracksTheConvergedSolve) {
  const LoopRun converged = RunLoop(GetParam(), 0);
  const LoopRun real_time = RunLoop(GetParam(), 1);
  ASSERT_EQ(converged.steps.size(), static_cast<size_t>(kLoopSteps));
  ASSERT_EQ(real_time.steps.size(), static_cast<size_t>(kLoopSteps));
  // Solves each real-time step's problem to convergence from cold: Reset to
  // its nominal z(k), then the step at its x(k) (u = K (x - z) + v_0).
  std::unique_ptr<TubeController> same_state = Controller(LoopSpec(GetParam(), 0));
  ASSERT_NE(same_state, nullptr);
  double worst_same_state = 0, worst_loop = 0;
  for (int k = 0; k < kLoopSteps; ++k) {
    const ControlStep& step = real_time.steps[k];
    ASSERT_EQ(converged.steps[k].status, SolveStatus::kOptimal) << "converged loop step " << k;
    EXPECT_EQ(step.solver, "sqp");
    EXPECT_LE(step.iterations, 1) << "step " << k;
    EXPECT_TRUE(std::isfinite(step.kkt_residual) && step.kkt_residual >= 0) << "step " << k;
    ASSERT_TRUE(same_state->Reset(step.nominal_state).ok());
    StatusOr<ControlStep> reference = same_state->Step(real_time.states[k]);
    ASSERT_TRUE(reference.ok()) << reference.status().ToString();
    ASSERT_EQ(reference->status, SolveStatus::kOptimal) << "same-state solve " << k;
    const double same_state_difference = std::abs(step.u[0] - reference->u[0]);
    const double loop_difference = std::abs(step.u[0] - converged.steps[k].u[0]);
    if (k >= kSettlingSteps) {
      EXPECT_FALSE(step.fallback) << "step " << k << ": " << SolveStatusName(step.status);
      EXPECT_TRUE(step.status == SolveStatus::kOptimal || step.status == SolveStatus::kIterationLimit)
          << "step " << k << ": " << SolveStatusName(step.status);
      EXPECT_LE(same_state_difference, GetParam().input_bound) << "step " << k;
      worst_same_state = std::max(worst_same_state, same_state_difference);
    }
    worst_loop = std::max(worst_loop, loop_difference);
  }
  EXPECT_LE(std::abs(real_time.steps.back().u[0] - converged.steps.back().u[0]), GetParam().final_loop_bound);
  std::printf("%s: settled same-state max %.3e, loop max %.3e, last %.3e\n", GetParam().name, worst_same_state,
              worst_loop, std::abs(real_time.steps.back().u[0] - converged.steps.back().u[0]));
}

// Measured (k >= 2): same-state differences at most 8.6e-10 (scenario) and
// 2.7e-9 (gradient), both at k = 2, and below 1e-11 from k = 3 on: bound 1e-8.
// The loops' inputs differ by up to 2.5 at k = 0..2 (the fallbacks) and by
// 2.8e-6 (scenario), 3.9e-5 (mismatch) and 3.6e-6 (gradient) at k = 19:
// bound 1e-4 on the last step.
INSTANTIATE_TEST_SUITE_P(
    PExp, RealTimeIteration,
    ::testing::Values(LoopCase{"scenario_model", RobustMethodKind::kScenario, 0, false, 1e-8, 1e-4},
                      LoopCase{"scenario_mismatch", RobustMethodKind::kScenario, 0, true, 1e-8, 1e-4},
                      LoopCase{"gradient_model", RobustMethodKind::kGradient, 0.1, false, 1e-8, 1e-4}),
    [](const ::testing::TestParamInfo<LoopCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace drc
