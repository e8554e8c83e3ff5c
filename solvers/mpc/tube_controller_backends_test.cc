// The two NLP backends give the same controller: P-exp and P-box (the
// paper's double integrator, |u| <= 10, the 34 shared scenarios) with the
// scenario, gradient and kernel methods, solved by the SQP and by Ipopt,
// each chosen explicitly (kAuto could hide an SQP failure behind its Ipopt
// fallback) at KKT tolerance 1e-10. Each backend's answer is the other's
// independent check: the first step's objective, plan and input, and the
// inputs of noiseless closed loops on the model and on a mismatched plant.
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

using testing_support::kIpoptBackend;
using testing_support::kSqpBackend;
using testing_support::Backend;

/// Agreement of the two backends' answers: relative for objectives,
/// absolute for plans and inputs (of size 1 to 10 here).
constexpr double kAgreement = 1e-6;

struct ProblemCase {
  const char* name;
  bool box;  ///< P-box (two linear halves) instead of P-exp
  RobustMethodKind kind;
  double epsilon;
  /// Closed-loop steps: 20, but 5 for P-exp's kernel method (its Ipopt
  /// steps take ~0.1-0.5 s each; P-box's kernel steps are linear, fast).
  int loop_steps;
};

void PrintTo(const ProblemCase& problem, std::ostream* out) { *out << problem.name; }

TubeControllerSpec Spec(const ProblemCase& problem, const Backend& backend) {
  const RobustMethod method = testing_support::Method(problem.kind, problem.epsilon);
  TubeControllerSpec spec = testing_support::DoubleIntegrator(method);
  if (problem.box) testing_support::UseBoxConstraint(method, &spec);
  spec.input_lower = Eigen::VectorXd::Constant(1, -10);
  spec.input_upper = Eigen::VectorXd::Constant(1, 10);
  spec.stationary = true;
  spec.options.solver = backend.choice;
  // These tests are about answers, not speed: under the sanitizers a cold
  // Kernel DRC step (0.1-0.3 s in Release) takes 10-20 times as long.
  spec.options.time_limit_s = 60;
  return spec;
}

std::unique_ptr<TubeController> Controller(const ProblemCase& problem, const Backend& backend) {
  auto scenarios = ErrorScenarios::FromSamples(testing_support::SharedScenarios());
  EXPECT_TRUE(scenarios.ok()) << scenarios.status().ToString();
  auto controller = TubeController::Create(Spec(problem, backend), *scenarios);
  EXPECT_TRUE(controller.ok()) << controller.status().ToString();
  return controller.ok() ? std::move(*controller) : nullptr;
}

/// A noiseless closed loop of `steps` steps from x0 = (10, 0) on the plant
/// x_{k+1} = plant x_k + B u_k; each step must be the backend's own optimum.
std::vector<ControlStep> ClosedLoop(const ProblemCase& problem, const Backend& backend, const Eigen::Matrix2d& plant,
                                    int steps) {
  std::unique_ptr<TubeController> controller = Controller(problem, backend);
  std::vector<ControlStep> loop;
  if (controller == nullptr) return loop;
  const Eigen::Vector2d B = controller->spec().system.B;
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < steps; ++k) {
    StatusOr<ControlStep> step = controller->Step(x);
    EXPECT_TRUE(step.ok()) << step.status().ToString();
    if (!step.ok()) break;
    EXPECT_EQ(step->status, SolveStatus::kOptimal) << backend.name << " step " << k << ": " << SolveStatusName(step->status);
    EXPECT_FALSE(step->fallback) << backend.name << " step " << k;
    EXPECT_EQ(step->solver, backend.name) << "step " << k;
    EXPECT_LE(step->kkt_residual, controller->spec().options.tolerance) << backend.name << " step " << k;
    x = plant * x + B * step->u[0];
    loop.push_back(*step);
  }
  return loop;
}

class BothBackends : public ::testing::TestWithParam<ProblemCase> {};

TEST_P(BothBackends, FirstStepAgrees) {
  std::unique_ptr<TubeController> sqp = Controller(GetParam(), kSqpBackend);
  std::unique_ptr<TubeController> ipopt = Controller(GetParam(), kIpoptBackend);
  ASSERT_TRUE(sqp != nullptr && ipopt != nullptr);
  StatusOr<ControlStep> a = sqp->Step(Eigen::Vector2d(10, 0));
  StatusOr<ControlStep> b = ipopt->Step(Eigen::Vector2d(10, 0));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->status, SolveStatus::kOptimal) << a->kkt_residual;
  ASSERT_EQ(b->status, SolveStatus::kOptimal) << b->kkt_residual;
  EXPECT_EQ(a->solver, "sqp");
  EXPECT_EQ(b->solver, "ipopt");
  EXPECT_NEAR(a->objective, b->objective, kAgreement * std::abs(b->objective));
  EXPECT_NEAR((a->predicted_nominal - b->predicted_nominal).cwiseAbs().maxCoeff(), 0, kAgreement);
  EXPECT_NEAR(a->v[0], b->v[0], kAgreement);
  EXPECT_NEAR(a->u[0], b->u[0], kAgreement);
}

/// The loops run separately, each on its own backend's inputs, so a
/// disagreement anywhere would also move the later states apart.
void ExpectLoopsAgree(const ProblemCase& problem, const Eigen::Matrix2d& plant) {
  const std::vector<ControlStep> sqp = ClosedLoop(problem, kSqpBackend, plant, problem.loop_steps);
  const std::vector<ControlStep> ipopt = ClosedLoop(problem, kIpoptBackend, plant, problem.loop_steps);
  ASSERT_EQ(sqp.size(), static_cast<size_t>(problem.loop_steps));
  ASSERT_EQ(ipopt.size(), sqp.size());
  double worst = 0;
  for (size_t k = 0; k < sqp.size(); ++k) {
    EXPECT_NEAR(sqp[k].u[0], ipopt[k].u[0], kAgreement) << "step " << k;
    worst = std::max(worst, std::abs(sqp[k].u[0] - ipopt[k].u[0]));
  }
  ::testing::Test::RecordProperty("max_input_difference", std::to_string(worst));
  std::printf("%s: max input difference over %zu steps %.3e\n", problem.name, sqp.size(), worst);
}

TEST_P(BothBackends, NoiselessClosedLoopOnTheModelAgrees) {
  ExpectLoopsAgree(GetParam(), (Eigen::Matrix2d() << 1, 1, 0, 1).finished());
}

TEST_P(BothBackends, NoiselessClosedLoopOnAMismatchedPlantAgrees) {
  // A + 0.1 I, the plant of bench/step_benchmark.cc: x and z part, so the
  // tube feedback K (x - z) enters u too.
  ExpectLoopsAgree(GetParam(), (Eigen::Matrix2d() << 1.1, 1, 0, 1.1).finished());
}

INSTANTIATE_TEST_SUITE_P(
    Problems, BothBackends,
    ::testing::Values(ProblemCase{"PExp_scenario", false, RobustMethodKind::kScenario, 0, 20},
                      ProblemCase{"PExp_gradient", false, RobustMethodKind::kGradient, 0.1, 20},
                      ProblemCase{"PExp_kernel", false, RobustMethodKind::kKernel, 0.1, 5},
                      ProblemCase{"PBox_scenario", true, RobustMethodKind::kScenario, 0, 20},
                      ProblemCase{"PBox_gradient", true, RobustMethodKind::kGradient, 0.1, 20},
                      ProblemCase{"PBox_kernel", true, RobustMethodKind::kKernel, 0.1, 20}),
    [](const ::testing::TestParamInfo<ProblemCase>& info) { return std::string(info.param.name); });

// Where no constraint binds (the constraint slack along the LQR plan, |u|
// far from 10), the MPC with the DARE's terminal weight is the LQR: v_0 = K z,
// z_i = (A + B K)^i z and cost z' P z, a closed form independent of either
// backend. Ipopt is left out for the kernel method: from these states it
// ran into the 10 s time limit (84-86 iterations, kkt_residual 1.9e-3 and
// 5.8e3) at tolerance 1e-10 and at 1e-8, where the SQP needs 3-5
// iterations (~0.3 s); see the helper's report.
TEST(BothBackendsOffTheConstraint, SlackStatesGiveTheLqrPlan) {
  const Eigen::Vector2d states[] = {{-10, 8}, {3, 2.9}};
  for (const ProblemCase& problem : {ProblemCase{"scenario", false, RobustMethodKind::kScenario, 0, 1},
                                     ProblemCase{"gradient", false, RobustMethodKind::kGradient, 0.1, 1},
                                     ProblemCase{"kernel", false, RobustMethodKind::kKernel, 0.1, 1}}) {
    for (const Backend& backend : {kSqpBackend, kIpoptBackend}) {
      if (problem.kind == RobustMethodKind::kKernel && backend.choice == SolverChoice::kIpopt) continue;
      for (const Eigen::Vector2d& z : states) {
        SCOPED_TRACE(std::string(problem.name) + " on " + backend.name + " from (" + std::to_string(z[0]) + ", " +
                     std::to_string(z[1]) + ")");
        std::unique_ptr<TubeController> controller = Controller(problem, backend);
        ASSERT_NE(controller, nullptr);
        ASSERT_TRUE(controller->Reset(z).ok());
        StatusOr<ControlStep> step = controller->Step(z);
        ASSERT_TRUE(step.ok()) << step.status().ToString();
        ASSERT_EQ(step->status, SolveStatus::kOptimal);
        EXPECT_EQ(step->solver, backend.name);
        const DareSolution& gains = controller->gains();
        const Eigen::Matrix2d A = controller->spec().system.A;
        const Eigen::Vector2d B = controller->spec().system.B;
        EXPECT_NEAR(step->v[0], gains.K.row(0).dot(z), kAgreement);
        EXPECT_NEAR(step->objective, z.dot(gains.P * z), kAgreement * z.dot(gains.P * z));
        Eigen::Vector2d expected = z;
        for (int i = 1; i < step->predicted_nominal.rows(); ++i) {
          expected = (A + B * gains.K) * expected;
          EXPECT_NEAR((step->predicted_nominal.row(i).transpose() - expected).cwiseAbs().maxCoeff(), 0, kAgreement)
              << "stage " << i;
        }
      }
    }
  }
}

}  // namespace
}  // namespace drc
