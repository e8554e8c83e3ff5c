// How a controller step scales: the P-exp step (scenario method) against
// the number of error scenarios (34 to 1000, horizon 10) and against the
// horizon (10 to 50, 34 scenarios), on the SQP and on Ipopt in one run.
// Each case runs whole 20-step closed loops from x0 = (10, 0); p50_ms is
// over the warm steps. bench/plot_scaling.sh plots the figures.
#include <benchmark/benchmark.h>

#include "bench/closed_loop_steps.h"
#include "common/percentile.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::bench {
namespace {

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
  std::unique_ptr<TubeController> controller = BenchmarkController(state, *spec, scenario_count);
  StepTimes times;
  if (controller == nullptr || !TimeClosedLoopSteps(state, *spec, controller.get(), &times)) return;
  state.counters["scenarios"] = scenario_count;
  state.counters["horizon"] = horizon;
  state.counters["p50_ms"] = Percentile(times.warm_ms, 0.50);
  state.counters["failed_steps"] = times.failed_steps;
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
