// A tube MPC controller step (the paper's double integrator, horizon 10, 34
// error scenarios) for each method and constraint, on each backend (the SQP
// and Ipopt, side by side in one run): each iteration is one
// Step of a closed loop that restarts from x0 = (10, 0) every 20 steps, so
// warm starts are measured as a control loop sees them. The counters p50_ms
// and p99_ms are over the individual steps (the first step of each loop is
// cold, 1 in 20, so p99 is a cold step; p95_warm_ms leaves them out).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "common/percentile.h"
#include "bench/closed_loop_steps.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::bench {
namespace {

void Step(benchmark::State& state, RobustMethodKind kind, double epsilon, bool box, SolverChoice solver) {
  PaperExperiment experiment;
  experiment.method = kind;
  experiment.epsilon = epsilon;
  experiment.solver = solver;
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
  std::unique_ptr<TubeController> controller = BenchmarkController(state, *spec, 34);
  StepTimes times;
  if (controller == nullptr || !TimeClosedLoopSteps(state, *spec, controller.get(), &times)) return;
  state.counters["p50_ms"] = Percentile(times.all_ms, 0.50);
  state.counters["p99_ms"] = Percentile(times.all_ms, 0.99);
  state.counters["p95_warm_ms"] = Percentile(times.warm_ms, 0.95);
  state.counters["failed_steps"] = times.failed_steps;
  state.counters["iterations"] = times.mean_iterations;
}

// Whole 20-step loops, so that the percentiles weigh cold and warm steps as
// a control loop meets them (a time-based stop would cut a loop short: a
// slow case then measured 4 steps, one of them cold). The loop counts keep
// each case near 5-60 s on one core and give the README's figures.

// Ipopt's loop counts are those of the previous rounds (its steps are ten
// to a hundred times slower); the SQP runs more loops in less time.
BENCHMARK_CAPTURE(Step, PExp_scenario_sqp, RobustMethodKind::kScenario, 0.0, false, SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 100);
BENCHMARK_CAPTURE(Step, PExp_scenario_ipopt, RobustMethodKind::kScenario, 0.0, false, SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 50);
BENCHMARK_CAPTURE(Step, PExp_gradient_sqp, RobustMethodKind::kGradient, 0.1, false, SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 30);
BENCHMARK_CAPTURE(Step, PExp_gradient_ipopt, RobustMethodKind::kGradient, 0.1, false, SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 10);
BENCHMARK_CAPTURE(Step, PExp_kernel_sqp, RobustMethodKind::kKernel, 0.1, false, SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 10);
BENCHMARK_CAPTURE(Step, PExp_kernel_ipopt, RobustMethodKind::kKernel, 0.1, false, SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 3);
BENCHMARK_CAPTURE(Step, PBox_scenario_sqp, RobustMethodKind::kScenario, 0.0, true, SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 200);
BENCHMARK_CAPTURE(Step, PBox_scenario_ipopt, RobustMethodKind::kScenario, 0.0, true, SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 50);
BENCHMARK_CAPTURE(Step, PBox_gradient_sqp, RobustMethodKind::kGradient, 0.1, true, SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 200);
BENCHMARK_CAPTURE(Step, PBox_gradient_ipopt, RobustMethodKind::kGradient, 0.1, true, SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 50);
BENCHMARK_CAPTURE(Step, PBox_kernel_sqp, RobustMethodKind::kKernel, 0.1, true, SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 200);
BENCHMARK_CAPTURE(Step, PBox_kernel_ipopt, RobustMethodKind::kKernel, 0.1, true, SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 50);

}  // namespace
}  // namespace drc::bench

BENCHMARK_MAIN();
