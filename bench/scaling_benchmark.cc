// How a controller step scales: the P-exp step (scenario method) against
// the number of error scenarios (34 to 1000, horizon 10) and against the
// horizon (10 to 50, 34 scenarios), on the SQP and on Ipopt in one run.
// Each case runs whole 20-step closed loops from x0 = (10, 0); p50_ms is
// over the warm steps. bench/plot_scaling.sh plots the figures.
#include <benchmark/benchmark.h>

#include <chrono>
#include <vector>

#include "common/percentile.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::bench {
namespace {

constexpr int kStepsPerLoop = 20;

void ScaledStep(benchmark::State& state, SolverChoice solver) {
  const int scenario_count = static_cast<int>(state.range(0));
  const int horizon = static_cast<int>(state.range(1));
  PaperExperiment experiment;
  experiment.solver = solver;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  if (!spec.ok()) {
    state.SkipWithError(spec.status().ToString().c_str());
    return;
  }
  spec->controller.horizon = horizon;
  auto gains = SolveDare(spec->controller.system, spec->controller.cost);
  auto scenarios =
      ErrorScenarios::Sample(gains->closed_loop, spec->noise, ErrorScenarioOptions{scenario_count, 40, 1});
  auto controller = TubeController::Create(spec->controller, *scenarios);
  if (!controller.ok()) {
    state.SkipWithError(controller.status().ToString().c_str());
    return;
  }
  const Eigen::Vector2d x0(10, 0);
  Eigen::VectorXd x = x0;
  const Eigen::Matrix2d plant = spec->controller.system.A + 0.1 * Eigen::Matrix2d::Identity();
  std::vector<double> warm_times_ms;
  int k = 0, failed_steps = 0;
  for (auto _ : state) {
    if (k == kStepsPerLoop) {
      state.PauseTiming();
      (void)(*controller)->Reset(x0);
      x = x0;
      k = 0;
      state.ResumeTiming();
    }
    const auto start = std::chrono::steady_clock::now();
    StatusOr<ControlStep> step = (*controller)->Step(x);
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!step.ok()) {
      state.SkipWithError(step.status().ToString().c_str());
      return;
    }
    if (step->status != SolveStatus::kOptimal) ++failed_steps;
    if (k > 0) warm_times_ms.push_back(elapsed_ms);
    x = plant * x + spec->controller.system.B * step->u;
    ++k;
  }
  state.counters["scenarios"] = scenario_count;
  state.counters["horizon"] = horizon;
  state.counters["p50_ms"] = Percentile(warm_times_ms, 0.50);
  state.counters["failed_steps"] = failed_steps;
}

void ScenarioSweep(benchmark::internal::Benchmark* benchmark) {
  for (int count : {34, 100, 300, 1000}) benchmark->Args({count, 10});
}
void HorizonSweep(benchmark::internal::Benchmark* benchmark) {
  for (int horizon : {10, 20, 30, 50}) benchmark->Args({34, horizon});
}

BENCHMARK_CAPTURE(ScaledStep, scenarios_sqp, SolverChoice::kSqp)
    ->Apply(ScenarioSweep)->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 5);
BENCHMARK_CAPTURE(ScaledStep, scenarios_ipopt, SolverChoice::kIpopt)
    ->Apply(ScenarioSweep)->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 2);
BENCHMARK_CAPTURE(ScaledStep, horizon_sqp, SolverChoice::kSqp)
    ->Apply(HorizonSweep)->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 5);
BENCHMARK_CAPTURE(ScaledStep, horizon_ipopt, SolverChoice::kIpopt)
    ->Apply(HorizonSweep)->Unit(benchmark::kMillisecond)->Iterations(kStepsPerLoop * 2);

}  // namespace
}  // namespace drc::bench

BENCHMARK_MAIN();
