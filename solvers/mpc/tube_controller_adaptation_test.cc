#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "solvers/mpc/tube_adaptation.h"
#include "solvers/mpc/tube_controller.h"
#include "solvers/mpc/tube_controller_test_support.h"

namespace drc {
namespace {

using testing_support::DoubleIntegrator;
using testing_support::Method;

using testing_support::BoxMuller;

const Eigen::Matrix2d kA = (Eigen::Matrix2d() << 1, 1, 0, 1).finished();
const Eigen::Vector2d kB(0.5, 1);

// The mismatched plant x+ = (A + 0.1 I) x + B u + w, w ~ N(0, 0.1 I).
class MismatchedPlant {
 public:
  explicit MismatchedPlant(std::uint64_t seed) : normals_(seed) {}
  Eigen::Vector2d Next(const Eigen::Vector2d& x, double u) {
    const Eigen::Vector2d w(std::sqrt(0.1) * normals_.Next(), std::sqrt(0.1) * normals_.Next());
    return (kA + 0.1 * Eigen::Matrix2d::Identity()) * x + kB * u + w;
  }

 private:
  BoxMuller normals_;
};

// The paper's double integrator with a gradient constraint (epsilon 0.1),
// its offline scenarios 20 Gaussian trajectories (0.1 I) of 30 steps, and
// the adaptation of `mode` comparing with the same Gaussian.
TubeControllerSpec AdaptiveSpec(AdaptationMode mode) {
  TubeControllerSpec spec = DoubleIntegrator(Method(RobustMethodKind::kGradient, 0.1));
  spec.noise = NoiseModel::Gaussian(0.1 * Eigen::Matrix2d::Identity());
  spec.adaptation.mode = mode;
  spec.adaptation.window = 4;
  spec.adaptation.refresh.min_window = 3;
  spec.adaptation.radius.model_samples = 60;
  spec.adaptation.radius.resamples = 50;
  spec.adaptation_seed = 2024;
  return spec;
}

ErrorScenarios OfflineScenarios(const TubeControllerSpec& spec) {
  StatusOr<DareSolution> gains = SolveDare(spec.system, spec.cost);
  EXPECT_TRUE(gains.ok());
  StatusOr<ErrorScenarios> scenarios = ErrorScenarios::Sample(
      gains->closed_loop, NoiseModel::Gaussian(0.1 * Eigen::Matrix2d::Identity()), ErrorScenarioOptions{20, 30, 7});
  EXPECT_TRUE(scenarios.ok());
  return std::move(*scenarios);
}

std::unique_ptr<TubeController> Build(const TubeControllerSpec& spec, const ErrorScenarios& scenarios) {
  StatusOr<std::unique_ptr<TubeController>> controller = TubeController::Create(spec, scenarios);
  EXPECT_TRUE(controller.ok()) << controller.status().ToString();
  return controller.ok() ? std::move(*controller) : nullptr;
}

TEST(TubeControllerAdaptation, OffIsThePaperController) {
  // Mode off with every other adaptation field changed: none of them is
  // read, so the steps are those of a spec that never touched them.
  const TubeControllerSpec plain = DoubleIntegrator(Method(RobustMethodKind::kGradient, 0.1));
  TubeControllerSpec off = AdaptiveSpec(AdaptationMode::kOff);
  off.adaptation.window = 7;
  off.adaptation_seed = 99;
  const ErrorScenarios scenarios = OfflineScenarios(plain);
  std::unique_ptr<TubeController> reference = Build(plain, scenarios);
  std::unique_ptr<TubeController> controller = Build(off, scenarios);
  ASSERT_TRUE(reference && controller);
  EXPECT_EQ(controller->state().window.capacity, 0);
  MismatchedPlant plant(3);
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < 4; ++k) {
    StatusOr<ControlStep> expected = reference->Step(x);
    StatusOr<ControlStep> step = controller->Step(x);
    ASSERT_TRUE(expected.ok() && step.ok());
    EXPECT_FALSE(step->adaptation.active) << "step " << k;
    EXPECT_FALSE(expected->adaptation.active);
    EXPECT_EQ(step->u[0], expected->u[0]) << "step " << k;
    EXPECT_EQ(step->v[0], expected->v[0]) << "step " << k;
    // No window is kept without adaptation.
    EXPECT_EQ(controller->state().window.residuals.size(), 0);
    EXPECT_FALSE(controller->state().window.has_last);
    x = plant.Next(x, step->u[0]);
  }
}

TEST(TubeControllerAdaptation, RestoredControllerContinuesExactly) {
  TubeControllerSpec spec = AdaptiveSpec(AdaptationMode::kRadiusAndRefresh);
  const ErrorScenarios scenarios = OfflineScenarios(spec);
  std::unique_ptr<TubeController> a = Build(spec, scenarios);
  ASSERT_TRUE(a);
  MismatchedPlant plant(11);
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < 4; ++k) {
    StatusOr<ControlStep> step = a->Step(x);
    ASSERT_TRUE(step.ok()) << step.status().ToString();
    x = plant.Next(x, step->u[0]);
  }
  const TubeControllerState saved = a->state();
  EXPECT_EQ(saved.step, 4);
  EXPECT_EQ(saved.window.residuals.rows(), 3);
  // B is built fresh and only given A's persisted state.
  std::unique_ptr<TubeController> b = Build(spec, scenarios);
  ASSERT_TRUE(b);
  ASSERT_TRUE(b->RestoreState(saved).ok());
  for (int k = 4; k < 6; ++k) {
    StatusOr<ControlStep> from_a = a->Step(x);
    StatusOr<ControlStep> from_b = b->Step(x);
    ASSERT_TRUE(from_a.ok() && from_b.ok());
    SCOPED_TRACE("step " + std::to_string(k));
    EXPECT_EQ(from_b->step, from_a->step);
    EXPECT_EQ(from_b->u, from_a->u);
    EXPECT_EQ(from_b->v, from_a->v);
    EXPECT_EQ(from_b->nominal_state, from_a->nominal_state);
    EXPECT_EQ(from_b->predicted_nominal, from_a->predicted_nominal);
    EXPECT_EQ(from_b->status, from_a->status);
    EXPECT_TRUE(from_a->adaptation.active);
    EXPECT_EQ(from_b->adaptation.radius, from_a->adaptation.radius);
    EXPECT_EQ(from_b->adaptation.shift, from_a->adaptation.shift);
    EXPECT_EQ(from_b->adaptation.concentration, from_a->adaptation.concentration);
    EXPECT_EQ(from_b->adaptation.scenario_source, from_a->adaptation.scenario_source);
    EXPECT_EQ(from_b->adaptation.window, from_a->adaptation.window);
    // The window is full (capacity 4) and refreshed from residuals alone.
    EXPECT_EQ(from_a->adaptation.window, 4);
    EXPECT_EQ(from_a->adaptation.scenario_source, ScenarioSource::kResiduals);
    // The online radius replaced the gradient constraint's 0.1.
    ASSERT_EQ(from_a->adaptation.radius.size(), 1u);
    EXPECT_GE(from_a->adaptation.radius[0], spec.adaptation.radius.floor);
    EXPECT_LE(from_a->adaptation.radius[0], spec.adaptation.radius.ceiling);
    x = plant.Next(x, from_a->u[0]);
  }
  // The persisted windows agree too.
  EXPECT_EQ(b->state().window.Flatten(), a->state().window.Flatten());
}

TEST(TubeControllerAdaptation, WindowFillsWithTheHandComputedResiduals) {
  TubeControllerSpec spec = AdaptiveSpec(AdaptationMode::kRefresh);
  const ErrorScenarios scenarios = OfflineScenarios(spec);
  std::unique_ptr<TubeController> controller = Build(spec, scenarios);
  ASSERT_TRUE(controller);
  const int capacity = spec.adaptation.window, min_window = spec.adaptation.refresh.min_window;
  MismatchedPlant plant(5);
  std::vector<Eigen::Vector2d> xs = {Eigen::Vector2d(10, 0)};
  std::vector<double> us;
  for (int k = 1; k <= 7; ++k) {
    SCOPED_TRACE("after step " + std::to_string(k));
    StatusOr<ControlStep> step = controller->Step(xs.back());
    ASSERT_TRUE(step.ok()) << step.status().ToString();
    us.push_back(step->u[0]);
    // k steps saw k measurements, so k - 1 residuals (the newest capacity).
    const int expected_rows = std::min(k - 1, capacity);
    const ResidualWindow& window = controller->state().window;
    ASSERT_EQ(window.residuals.rows(), expected_rows);
    EXPECT_EQ(window.capacity, capacity);
    EXPECT_EQ(step->adaptation.window, expected_rows);
    EXPECT_TRUE(window.has_last);
    EXPECT_EQ(window.last_input[0], step->u[0]);
    if (k >= 2) {
      // r = x(k-1) - A x(k-2) - B u(k-2) with the model's A = [1 1; 0 1],
      // B = (0.5, 1), by hand.
      const Eigen::Vector2d& now = xs[static_cast<size_t>(k - 1)];
      const Eigen::Vector2d& before = xs[static_cast<size_t>(k - 2)];
      const double u = us[static_cast<size_t>(k - 2)];
      EXPECT_EQ(window.residuals(expected_rows - 1, 0), (now[0] - (before[0] + before[1])) - 0.5 * u);
      EXPECT_EQ(window.residuals(expected_rows - 1, 1), (now[1] - before[1]) - u);
    }
    // Empty window: the offline scenarios; shorter than min_window: mixed;
    // then the residuals alone.
    const ScenarioSource expected_source = expected_rows == 0          ? ScenarioSource::kModel
                                           : expected_rows < min_window ? ScenarioSource::kMixed
                                                                        : ScenarioSource::kResiduals;
    EXPECT_EQ(step->adaptation.scenario_source, expected_source) << ScenarioSourceName(step->adaptation.scenario_source);
    xs.push_back(plant.Next(xs.back(), step->u[0]));
  }
  // The full window holds the last four residuals, oldest first.
  const ResidualWindow& window = controller->state().window;
  for (int row = 0; row < capacity; ++row) {
    const size_t k = static_cast<size_t>(7 - capacity + row);  // residual of x(k) from x(k-1)
    EXPECT_EQ(window.residuals(row, 1), (xs[k][1] - xs[k - 1][1]) - us[k - 1]) << "row " << row;
  }
}

TEST(TubeControllerAdaptation, ResetAndRestoreGuardTheWindow) {
  TubeControllerSpec spec = AdaptiveSpec(AdaptationMode::kRefresh);
  const ErrorScenarios scenarios = OfflineScenarios(spec);
  std::unique_ptr<TubeController> controller = Build(spec, scenarios);
  ASSERT_TRUE(controller);
  MismatchedPlant plant(8);
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < 3; ++k) {
    StatusOr<ControlStep> step = controller->Step(x);
    ASSERT_TRUE(step.ok());
    x = plant.Next(x, step->u[0]);
  }
  const TubeControllerState filled = controller->state();
  ASSERT_EQ(filled.window.residuals.rows(), 2);

  // A reset is a new episode: an empty window of the same capacity.
  ASSERT_TRUE(controller->Reset(Eigen::Vector2d(5, 1)).ok());
  EXPECT_EQ(controller->state().step, 0);
  EXPECT_EQ(controller->state().window.residuals.rows(), 0);
  EXPECT_EQ(controller->state().window.capacity, spec.adaptation.window);
  EXPECT_FALSE(controller->state().window.has_last);
  StatusOr<ControlStep> first = controller->Step(Eigen::Vector2d(5, 1));
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->adaptation.window, 0);  // nothing from before the reset
  EXPECT_EQ(first->adaptation.scenario_source, ScenarioSource::kModel);

  // A window of another capacity is not this controller's.
  TubeControllerState other = filled;
  other.window.capacity = spec.adaptation.window + 1;
  Status refused = controller->RestoreState(other);
  EXPECT_EQ(refused.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(refused.field(), "state.window");
  // Nor one of another state dimension or input count.
  other = filled;
  other.window.residuals = Eigen::MatrixXd::Zero(1, 3);
  EXPECT_EQ(controller->RestoreState(other).field(), "state.window");
  other = filled;
  other.window.inputs = 2;
  EXPECT_EQ(controller->RestoreState(other).field(), "state.window");
  // Nor one holding more residuals than its capacity.
  other = filled;
  other.window.residuals = Eigen::MatrixXd::Zero(spec.adaptation.window + 1, 2);
  EXPECT_EQ(controller->RestoreState(other).field(), "state.window");
  EXPECT_TRUE(controller->RestoreState(filled).ok());

  // Without adaptation a state carrying a window is refused.
  std::unique_ptr<TubeController> off = Build(DoubleIntegrator(Method(RobustMethodKind::kGradient, 0.1)), scenarios);
  ASSERT_TRUE(off);
  TubeControllerState carrying = filled;
  carrying.has_plan = false;  // so that only the window can be wrong
  refused = off->RestoreState(carrying);
  EXPECT_EQ(refused.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(refused.field(), "state.window");
  carrying.window = ResidualWindow{};
  carrying.window.residuals = Eigen::MatrixXd::Zero(1, 2);  // capacity 0 but a residual
  EXPECT_EQ(off->RestoreState(carrying).field(), "state.window");
  carrying.window = ResidualWindow{};
  EXPECT_TRUE(off->RestoreState(carrying).ok());
}

TEST(TubeControllerAdaptation, RefreshThatLeavesNoInputFallsBackToTheModel) {
  // |u| <= 10: the offline scenarios' K e spreads far less than the width
  // 20 (about 2 here), so the bounds leave room. One measurement 50 units
  // off in x1 puts a residual ~(50, 0) next to a ~0 one in the pool (and
  // the padding at their mean ~(25, 0)); K = (-0.43, -1.03), so scenarios
  // that drew different pool rows differ in K e by ~0.43 * 25 to 0.43 * 50
  // at once, and more as the draws add up over the horizon: wider than 20.
  // Both sides of this are asserted below on the actual numbers.
  TubeControllerSpec spec = AdaptiveSpec(AdaptationMode::kRefresh);
  spec.adaptation.window = 10;
  spec.adaptation.refresh.min_window = 10;
  spec.input_lower = Eigen::VectorXd::Constant(1, -10);
  spec.input_upper = Eigen::VectorXd::Constant(1, 10);
  const ErrorScenarios scenarios = OfflineScenarios(spec);
  std::unique_ptr<TubeController> controller = Build(spec, scenarios);
  ASSERT_TRUE(controller);
  const Eigen::RowVector2d K = controller->gains().K;
  auto spread = [&K](const Eigen::MatrixXd& at) {
    const Eigen::VectorXd feedback = at * K.transpose();
    return feedback.maxCoeff() - feedback.minCoeff();
  };
  double offline_spread = 0;
  for (int t = 0; t <= scenarios.steps(); ++t) offline_spread = std::max(offline_spread, spread(scenarios.At(t)));
  ASSERT_LT(offline_spread, 20.0);

  // Two ordinary steps on the model itself (w = 0): the refresh is usable.
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < 2; ++k) {
    StatusOr<ControlStep> step = controller->Step(x);
    ASSERT_TRUE(step.ok()) << step.status().ToString();
    EXPECT_EQ(step->adaptation.scenario_source, k == 0 ? ScenarioSource::kModel : ScenarioSource::kMixed);
    x = kA * x + kB * step->u[0];
  }
  const Eigen::Vector2d off_by_fifty = x + Eigen::Vector2d(50, 0);

  // The premise, checked on the decision the step will make: the same
  // adaptation (same options, noise, scenarios, methods, closed loop, seed)
  // given the window the step forms.
  StatusOr<TubeAdaptation> replica =
      TubeAdaptation::Create(spec.adaptation, spec.noise, scenarios, {spec.constraints[0].method},
                             controller->gains().closed_loop, spec.adaptation_seed);
  ASSERT_TRUE(replica.ok());
  ResidualWindow window = controller->state().window;
  window.Observe(off_by_fifty, kA, kB);
  ASSERT_EQ(window.residuals.rows(), 2);
  StatusOr<TubeAdaptation::Decision> decision = replica->Decide(controller->state().step, window);
  ASSERT_TRUE(decision.ok());
  ASSERT_EQ(decision->report.scenario_source, ScenarioSource::kMixed);
  ASSERT_GT(decision->scenarios.count(), 0);
  double refreshed_spread = 0;
  for (int i = 0; i < spec.horizon; ++i) {
    const int t = std::min(controller->state().step + i, scenarios.steps());
    refreshed_spread = std::max(refreshed_spread, spread(decision->scenarios.At(t)));
  }
  ASSERT_GT(refreshed_spread, 20.0);

  // The step runs on the offline scenarios and says so.
  StatusOr<ControlStep> step = controller->Step(off_by_fifty);
  ASSERT_TRUE(step.ok()) << step.status().ToString();
  EXPECT_TRUE(step->adaptation.active);
  EXPECT_EQ(step->adaptation.scenario_source, ScenarioSource::kModel);
  EXPECT_EQ(step->adaptation.window, 2);
  // The tightened input bounds of the offline set hold v_0.
  EXPECT_LE(std::abs(step->v[0]), 10.0);
  EXPECT_TRUE(controller->scenarios().Flatten() == scenarios.Flatten());
}

// Known bug (reported, not fixed here): a stationary controller on
// user-supplied error samples (steps() == 0) refreshes to an all-zero set
// (TubeAdaptation::Decide samples with the offline steps, 0, so only e(0) =
// 0 is drawn), dropping the tube's tightening the moment the window has a
// residual. Enable once the refresh draws a settled set for such scenarios.
TEST(TubeControllerAdaptation, RefreshOnUserSamplesKeepsATube) {
  TubeControllerSpec spec = AdaptiveSpec(AdaptationMode::kAuto);
  spec.stationary = true;
  StatusOr<ErrorScenarios> scenarios = ErrorScenarios::FromSamples(testing_support::SharedScenarios());
  ASSERT_TRUE(scenarios.ok());
  std::unique_ptr<TubeController> controller = Build(spec, *scenarios);
  ASSERT_TRUE(controller);
  MismatchedPlant plant(5);
  Eigen::Vector2d x(10, 0);
  for (int k = 0; k < 3; ++k) {
    StatusOr<ControlStep> step = controller->Step(x);
    ASSERT_TRUE(step.ok());
    if (step->adaptation.scenario_source != ScenarioSource::kModel) {
      // The refreshed errors are sums of plant residuals (x1 and x2 both
      // move by ~0.1 x per step under the mismatch): not all zero.
      EXPECT_GT(controller->scenarios().At(0).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    }
    x = plant.Next(x, step->u[0]);
  }
}

}  // namespace
}  // namespace drc
