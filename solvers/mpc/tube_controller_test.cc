#include "solvers/mpc/tube_controller.h"

#include <cmath>
#include <algorithm>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/mpc/tube_controller_test_support.h"

namespace drc {
namespace {

using testing_support::Backend;
using testing_support::DoubleIntegrator;
using testing_support::SharedScenarios;

// The tests that hold for any backend run on each, chosen explicitly (see
// tube_controller_test_support.h): the parameter is the backend.
class TubeControllerOnEachBackend : public ::testing::TestWithParam<Backend> {
 protected:
  TubeControllerSpec Spec(RobustMethod method) const {
    TubeControllerSpec spec = DoubleIntegrator(method);
    spec.options.solver = GetParam().choice;
    return spec;
  }
};

// 30 Gaussian error trajectories (noise 0.1 I) of 20 steps, seed 7.
StatusOr<ErrorScenarios> SampledScenarios(const DareSolution& gains) {
  return ErrorScenarios::Sample(gains.closed_loop, NoiseModel::Gaussian(0.1 * Eigen::Matrix2d::Identity()),
                                ErrorScenarioOptions{20, 30, 7});
}

INSTANTIATE_TEST_SUITE_P(Backends, TubeControllerOnEachBackend,
                         ::testing::Values(testing_support::kSqpBackend, testing_support::kIpoptBackend),
                         testing_support::BackendName);

TEST_P(TubeControllerOnEachBackend, FirstStepIsPExp) {
  // Stationary scenarios, e0 = 0 and no input bounds: step 0 is P-exp
  // without its |v| <= 10, which is inactive at P-exp's optimum.
  auto scenarios = ErrorScenarios::FromSamples(SharedScenarios());
  ASSERT_TRUE(scenarios.ok());
  TubeControllerSpec spec = Spec(RobustMethod{});
  spec.stationary = true;
  auto controller = TubeController::Create(spec, *scenarios);
  ASSERT_TRUE(controller.ok()) << controller.status().ToString();
  auto step = (*controller)->Step(Eigen::Vector2d(10, 0));
  ASSERT_TRUE(step.ok()) << step.status().ToString();
  ASSERT_EQ(step->status, SolveStatus::kOptimal);
  EXPECT_LT(step->v.cwiseAbs().maxCoeff(), 10);
  EXPECT_NEAR(step->objective, 276.558784802708, 1e-6);
  // The DARE's P of the double integrator with Q = I, R = 1 (closed form).
  EXPECT_NEAR((*controller)->gains().P(0, 1), 1.118033988749895, 1e-9);
  // u = K (x - z) + v_0 with x = z.
  EXPECT_NEAR(step->u[0], step->v[0], 1e-12);
  EXPECT_EQ(step->predicted_nominal.rows(), 11);
  EXPECT_LE(step->kkt_residual, spec.options.tolerance);
  EXPECT_EQ(step->solver, GetParam().name);
}

TEST(TubeController, EachBackendSolvesPExpAndSaysSo) {
  auto scenarios = ErrorScenarios::FromSamples(SharedScenarios());
  ASSERT_TRUE(scenarios.ok());
  for (auto [choice, who] : {std::pair{SolverChoice::kIpopt, "ipopt"}, std::pair{SolverChoice::kSqp, "sqp"}}) {
    TubeControllerSpec spec = DoubleIntegrator(RobustMethod{});
    spec.stationary = true;
    spec.options.solver = choice;
    auto controller = TubeController::Create(spec, *scenarios);
    ASSERT_TRUE(controller.ok()) << controller.status().ToString();
    auto step = (*controller)->Step(Eigen::Vector2d(10, 0));
    ASSERT_TRUE(step.ok()) << step.status().ToString();
    EXPECT_EQ(step->solver, who);
    EXPECT_EQ(step->status, SolveStatus::kOptimal) << who;
    EXPECT_FALSE(step->fallback);
    EXPECT_NEAR(step->objective, 276.558784802708, 1e-6) << who;
    EXPECT_LE(step->kkt_residual, spec.options.tolerance) << who;
  }
}

// Real-time mode: one SQP iteration per step. A step is either the
// iterate (optimal, or iteration_limit at a feasible point: applied and kept
// as the plan) or the fallback; an applied iterate meets the dynamics.
TEST(TubeController, RealTimeStepsApplyFeasibleIterates) {
  RobustMethod method;
  method.kind = RobustMethodKind::kGradient;
  method.epsilon = 0.1;
  TubeControllerSpec spec = DoubleIntegrator(method);
  spec.stationary = true;
  spec.options.solver = SolverChoice::kSqp;
  spec.options.real_time_iterations = 1;
  auto controller = TubeController::Create(spec, *ErrorScenarios::FromSamples(SharedScenarios()));
  ASSERT_TRUE(controller.ok()) << controller.status().ToString();
  const Eigen::Matrix2d A = spec.system.A;
  const Eigen::Vector2d B = spec.system.B;
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < 4; ++k) {
    auto step = (*controller)->Step(x);
    ASSERT_TRUE(step.ok()) << step.status().ToString();
    EXPECT_EQ(step->solver, "sqp");
    EXPECT_LE(step->iterations, 1);
    EXPECT_FALSE(std::isnan(step->kkt_residual));
    if (step->fallback) {
      EXPECT_NE(step->status, SolveStatus::kOptimal) << "step " << k;
    } else {
      EXPECT_TRUE(step->status == SolveStatus::kOptimal || step->status == SolveStatus::kIterationLimit)
          << "step " << k << ": " << SolveStatusName(step->status);
      // The applied plan is the iterate: v_0 first, and z_1 = A z_0 + B v_0.
      const Eigen::VectorXd& plan = (*controller)->state().plan.w;
      EXPECT_EQ(plan[0], step->v[0]);
      const Eigen::Vector2d z1 = A * step->nominal_state + B * step->v[0];
      EXPECT_LT((step->predicted_nominal.row(1).transpose() - z1).cwiseAbs().maxCoeff(), 1e-6) << "step " << k;
      EXPECT_LT(((*controller)->state().nominal - z1).cwiseAbs().maxCoeff(), 1e-6);
    }
    x = A * x + B * step->u[0];
  }
}

TEST_P(TubeControllerOnEachBackend, WarmStartedStepEqualsColdSolve) {
  RobustMethod method;
  method.kind = RobustMethodKind::kGradient;
  method.epsilon = 0.1;
  const TubeControllerSpec spec = Spec(method);
  auto gains = SolveDare(spec.system, spec.cost);
  ASSERT_TRUE(gains.ok());
  auto scenarios = SampledScenarios(*gains);
  ASSERT_TRUE(scenarios.ok());
  auto warm = TubeController::Create(spec, *scenarios);
  auto cold = TubeController::Create(spec, *scenarios);
  ASSERT_TRUE(warm.ok() && cold.ok());
  const Eigen::Vector2d x0(10, 0), x1(9.2, -1.1), x2(7.9, -1.5);
  ASSERT_TRUE((*warm)->Step(x0).ok());
  ASSERT_TRUE((*warm)->Step(x1).ok());
  auto warm_step = (*warm)->Step(x2);
  ASSERT_TRUE(warm_step.ok());
  // The cold controller jumps to the same state without a plan to start from.
  ASSERT_TRUE((*cold)->Step(x0).ok());
  ASSERT_TRUE((*cold)->Step(x1).ok());
  TubeControllerState state = (*cold)->state();
  state.has_plan = false;
  ASSERT_TRUE((*cold)->RestoreState(state).ok());
  auto cold_step = (*cold)->Step(x2);
  ASSERT_TRUE(cold_step.ok());
  EXPECT_EQ(warm_step->status, SolveStatus::kOptimal);
  EXPECT_EQ(cold_step->status, SolveStatus::kOptimal);
  EXPECT_EQ(warm_step->solver, GetParam().name);
  EXPECT_NEAR(warm_step->u[0], cold_step->u[0], 1e-6);
  EXPECT_NEAR((warm_step->predicted_nominal - cold_step->predicted_nominal).cwiseAbs().maxCoeff(), 0, 1e-5);
}

TEST(TubeController, ShiftedPlanMovesEachStagesMultipliersAndAuxiliariesOneStage) {
  // Gradient regularization over time-varying scenarios: the NLP is
  // w = [v_0..v_9 (1 each) | z_1..z_10 (2 each) | s_1..s_10], rows = the 20
  // dynamics rows (two per stage), then per stage i = 1..10 one block of
  // scenario rows C + s <= 0 and gradient-norm rows, the same count each.
  const TubeControllerSpec spec = DoubleIntegrator(testing_support::Method(RobustMethodKind::kGradient, 0.1));
  auto gains = SolveDare(spec.system, spec.cost);
  ASSERT_TRUE(gains.ok());
  auto scenarios = SampledScenarios(*gains);
  ASSERT_TRUE(scenarios.ok());
  auto controller = TubeController::Create(spec, *scenarios);
  ASSERT_TRUE(controller.ok());
  ASSERT_TRUE((*controller)->Step(Eigen::Vector2d(10, 0)).ok());
  const NlpWarmStart& plan = (*controller)->state().plan;
  const int horizon = 10, dynamics_rows = 20, first_auxiliary = 30;
  ASSERT_EQ(plan.w.size(), 40);
  const int robust_rows = static_cast<int>(plan.constraint_multipliers.size()) - dynamics_rows;
  ASSERT_EQ(robust_rows % horizon, 0);
  const int rows_per_stage = robust_rows / horizon;
  ASSERT_GT(rows_per_stage, 30);  // the scenario rows and the gradient-norm rows
  const NlpWarmStart shifted = (*controller)->ShiftedPlan(plan);
  for (int i = 0; i < horizon; ++i) {
    const int from = std::min(i + 1, horizon - 1);  // the last stage keeps its own
    SCOPED_TRACE("stage index " + std::to_string(i));
    EXPECT_EQ(shifted.w[first_auxiliary + i], plan.w[first_auxiliary + from]);
    EXPECT_EQ(shifted.constraint_multipliers.segment(2 * i, 2), plan.constraint_multipliers.segment(2 * from, 2));
    EXPECT_EQ(shifted.constraint_multipliers.segment(dynamics_rows + i * rows_per_stage, rows_per_stage),
              plan.constraint_multipliers.segment(dynamics_rows + from * rows_per_stage, rows_per_stage));
    EXPECT_EQ(shifted.bound_lower_multipliers[first_auxiliary + i], plan.bound_lower_multipliers[first_auxiliary + from]);
  }
  // Inputs and states move one stage; the terminal law closes the plan.
  EXPECT_EQ(shifted.w[0], plan.w[1]);
  EXPECT_EQ(shifted.w.segment(10, 2), plan.w.segment(12, 2));
  const Eigen::Vector2d terminal = plan.w.segment(28, 2);
  EXPECT_NEAR(shifted.w[9], (gains->K * terminal)[0], 1e-12);
  EXPECT_LT((shifted.w.segment(28, 2) - gains->closed_loop * terminal).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_P(TubeControllerOnEachBackend, InfeasibleStepFallsBackWithoutThrowing) {
  // A constraint no nominal state can meet: x2 <= -100 and x2 >= 100.
  TubeControllerSpec spec = Spec(RobustMethod{});
  auto impossible = ExpressionConstraint::Create("abs(x2 + xi2) + 100", 2, 2);
  ASSERT_TRUE(impossible.ok());
  spec.constraints.push_back({std::move(*impossible), RobustMethod{}});
  spec.stationary = true;
  spec.options.time_limit_s = 1;
  auto controller = TubeController::Create(spec, *ErrorScenarios::FromSamples(SharedScenarios()));
  ASSERT_TRUE(controller.ok());
  auto step = (*controller)->Step(Eigen::Vector2d(10, 0));
  ASSERT_TRUE(step.ok());
  EXPECT_NE(step->status, SolveStatus::kOptimal);
  EXPECT_TRUE(step->fallback);
  EXPECT_TRUE(step->u.allFinite());
  EXPECT_EQ((*controller)->state().step, 1);
  // No plan yet: the nominal follows the LQR law, v_0 = K z, inside |v| <= 10
  // here (K z = -6.2 at z = (10, 0)), and the prediction is (A + B K)^i z_1.
  const Eigen::RowVectorXd K = (*controller)->gains().K;
  const Eigen::Vector2d z0(10, 0);
  ASSERT_LT(std::abs(K.dot(z0)), 9);
  EXPECT_NEAR(step->v[0], K.dot(z0), 1e-12);
  const Eigen::Matrix2d A = spec.system.A;
  const Eigen::Vector2d B = spec.system.B;
  const Eigen::Vector2d z1 = A * z0 + B * K.dot(z0);
  EXPECT_LT((step->predicted_nominal.row(1).transpose() - z1).norm(), 1e-12);
  EXPECT_LT((step->predicted_nominal.row(2).transpose() - (A + B * K) * z1).norm(), 1e-12);
  EXPECT_LT(((*controller)->state().nominal - z1).norm(), 1e-12);
}

TEST_P(TubeControllerOnEachBackend, FailuresInARowWalkTheLastOptimalPlan) {
  // Two controllers of the same structure: one always feasible, one never.
  // The infeasible one, given the feasible one's optimal plan, applies that
  // plan's v_1, then v_2, ... as its fallback.
  TubeControllerSpec feasible_spec = Spec(RobustMethod{});
  feasible_spec.constraints.push_back({*ExpressionConstraint::Create("x2 + xi2 - 100", 2, 2), RobustMethod{}});
  feasible_spec.stationary = true;
  TubeControllerSpec impossible_spec = feasible_spec;
  impossible_spec.constraints.back().constraint = *ExpressionConstraint::Create("abs(x2 + xi2) + 100", 2, 2);
  impossible_spec.options.time_limit_s = 1;
  auto feasible = TubeController::Create(feasible_spec, *ErrorScenarios::FromSamples(SharedScenarios()));
  auto impossible = TubeController::Create(impossible_spec, *ErrorScenarios::FromSamples(SharedScenarios()));
  ASSERT_TRUE(feasible.ok() && impossible.ok());
  auto first = (*feasible)->Step(Eigen::Vector2d(10, 0));
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->status, SolveStatus::kOptimal);
  ASSERT_TRUE((*impossible)->RestoreState((*feasible)->state()).ok());
  const Eigen::VectorXd plan = (*feasible)->state().plan.w;  // v_0..v_(N-1), then z_1..z_N
  for (int k = 1; k <= 2; ++k) {
    auto step = (*impossible)->Step((*impossible)->state().nominal);
    ASSERT_TRUE(step.ok());
    EXPECT_TRUE(step->fallback);
    EXPECT_NEAR(step->v[0], plan[k], 1e-12) << "step " << k;
    EXPECT_TRUE((*impossible)->state().has_plan);
  }
}

TEST(TubeController, RejectsBadInput) {
  TubeControllerSpec spec = DoubleIntegrator(RobustMethod{});
  spec.horizon = 0;
  // Failures name the spec's own members (argument_path.h), not a request's fields.
  auto field_of = [](const TubeControllerSpec& bad) {
    return TubeController::Create(bad, *ErrorScenarios::FromSamples(SharedScenarios())).status().field();
  };
  EXPECT_EQ(field_of(spec), "horizon");
  spec = DoubleIntegrator(RobustMethod{});
  spec.system.A = Eigen::Matrix2d::Identity() * 2;
  spec.system.B = Eigen::Vector2d(0, 0);
  EXPECT_EQ(field_of(spec), "system");
  spec = DoubleIntegrator(RobustMethod{});
  spec.system.A(0, 0) = NAN;
  EXPECT_EQ(field_of(spec), "system.A");
  spec = DoubleIntegrator(RobustMethod{});
  spec.constraints[0].method.epsilon = -1;
  EXPECT_EQ(field_of(spec), "constraints[0].method.epsilon");
  spec = DoubleIntegrator(RobustMethod{});
  spec.input_lower = Eigen::VectorXd::Constant(1, 1);
  spec.input_upper = Eigen::VectorXd::Constant(1, 0);
  EXPECT_EQ(field_of(spec), "input_upper[0]");
  spec.input_upper = Eigen::Vector2d(1, 2);
  EXPECT_EQ(field_of(spec), "input_upper");
  spec = DoubleIntegrator(RobustMethod{});
  spec.initial_state = Eigen::Vector3d::Zero();
  EXPECT_EQ(field_of(spec), "initial_state");
  spec = DoubleIntegrator(RobustMethod{});
  auto controller = TubeController::Create(spec, *ErrorScenarios::FromSamples(SharedScenarios()));
  ASSERT_TRUE(controller.ok());
  EXPECT_EQ((*controller)->Step(Eigen::Vector3d(1, 2, 3)).status().field(), "x");
  EXPECT_EQ((*controller)->Step(Eigen::Vector2d(NAN, 0)).status().field(), "x");
  EXPECT_EQ((*controller)->Reset(Eigen::Vector3d(1, 2, 3)).field(), "x0");
  TubeControllerState foreign;
  foreign.nominal = Eigen::Vector3d::Zero();
  EXPECT_EQ((*controller)->RestoreState(foreign).field(), "state");
  foreign.nominal = Eigen::Vector2d::Zero();
  foreign.has_plan = true;
  foreign.plan.w = Eigen::VectorXd::Zero(1);
  EXPECT_EQ((*controller)->RestoreState(foreign).field(), "state.plan");
}

}  // namespace
}  // namespace drc
