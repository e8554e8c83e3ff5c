// Solve times of the benchmark problems P-exp and P-box, one core, cold
// start (a fresh NLP every iteration, one Ipopt application reused).
#include <benchmark/benchmark.h>

#include "bench/benchmark_problems.h"

namespace drc::bench {
namespace {

void SolveProblem(benchmark::State& state, BenchmarkConstraint constraint, RobustMethod method) {
  StatusOr<BenchmarkData> data = LoadBenchmarkData(DefaultBenchmarkPath());
  if (!data.ok()) {
    state.SkipWithError(data.status().ToString().c_str());
    return;
  }
  StatusOr<ScenarioProgram> program = BuildBenchmarkProgram(*data, constraint, method);
  if (!program.ok()) {
    state.SkipWithError(program.status().ToString().c_str());
    return;
  }
  NlpBackend backend;
  SolverOptions options;
  options.solver = SolverChoice::kIpopt;
  ScenarioProgramResult result;
  for (auto _ : state) {
    const Status status = SolveScenarioProgram(*program, options, &backend, &result);
    if (!status.ok() || result.status != SolveStatus::kOptimal) {
      state.SkipWithError("solve failed");
      return;
    }
    benchmark::DoNotOptimize(result.objective);
  }
  state.counters["iterations"] = result.iterations;
  state.counters["ipopt_ms"] = result.solve_time_ms;
}

RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
}

BENCHMARK_CAPTURE(SolveProblem, PExp_scenario, BenchmarkConstraint::kExp, Method(RobustMethodKind::kScenario, 0))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PBox_scenario, BenchmarkConstraint::kBox, Method(RobustMethodKind::kScenario, 0))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_gradient, BenchmarkConstraint::kExp, Method(RobustMethodKind::kGradient, 0.1))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_kernel, BenchmarkConstraint::kExp, Method(RobustMethodKind::kKernel, 0.1))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drc::bench

BENCHMARK_MAIN();
