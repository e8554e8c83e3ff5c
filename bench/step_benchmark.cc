// A tube MPC controller step (the paper's double integrator, horizon 10, 34
// error scenarios) for each method and constraint: each iteration is one
// Step of a closed loop that restarts from x0 = (10, 0) every 20 steps, so
// warm starts are measured as a control loop sees them.
#include <benchmark/benchmark.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::bench {
namespace {

void Step(benchmark::State& state, RobustMethodKind kind, double epsilon, bool box) {
  PaperExperiment experiment;
  experiment.method = kind;
  experiment.epsilon = epsilon;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  if (box) {
    // P-box: C_lin = |x2 + xi2| - 3 as its two linear halves.
    spec->controller.constraints.clear();
    for (double sign : {1.0, -1.0}) {
      auto half = LinearConstraint::Create(Eigen::Vector2d(0, sign), Eigen::Vector2d(0, sign), 3);
      RobustMethod method;
      method.kind = kind;
      method.epsilon = epsilon;
      spec->controller.constraints.push_back({std::move(*half), method});
    }
  }
  auto gains = SolveDare(spec->controller.system, spec->controller.cost);
  auto scenarios = ErrorScenarios::Sample(gains->closed_loop, spec->noise, ErrorScenarioOptions{34, 40, 1});
  auto controller = TubeController::Create(spec->controller, *scenarios);
  if (!controller.ok()) {
    state.SkipWithError(controller.status().ToString().c_str());
    return;
  }
  const Eigen::Vector2d x0(10, 0);
  Eigen::VectorXd x = x0;
  const Eigen::Matrix2d plant = spec->controller.system.A + 0.1 * Eigen::Matrix2d::Identity();
  int k = 0;
  for (auto _ : state) {
    if (k == 20) {
      state.PauseTiming();
      (void)(*controller)->Reset(x0);
      x = x0;
      k = 0;
      state.ResumeTiming();
    }
    StatusOr<ControlStep> step = (*controller)->Step(x);
    if (!step.ok()) {
      state.SkipWithError(step.status().ToString().c_str());
      return;
    }
    x = plant * x + spec->controller.system.B * step->u;
    ++k;
  }
}

BENCHMARK_CAPTURE(Step, PExp_scenario, RobustMethodKind::kScenario, 0.0, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Step, PExp_gradient, RobustMethodKind::kGradient, 0.1, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Step, PExp_kernel, RobustMethodKind::kKernel, 0.1, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Step, PBox_scenario, RobustMethodKind::kScenario, 0.0, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Step, PBox_gradient, RobustMethodKind::kGradient, 0.1, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Step, PBox_kernel, RobustMethodKind::kKernel, 0.1, true)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drc::bench

BENCHMARK_MAIN();
