// Solve times of the benchmark problems P-exp and P-box, one core, cold
// start (a fresh NLP every iteration, one backend reused), on the SQP and on
// Ipopt side by side.
#include <benchmark/benchmark.h>

#include "bench/benchmark_problems.h"

namespace drc::bench {
namespace {

void SolveProblem(benchmark::State& state, BenchmarkConstraint constraint, RobustMethod method,
                  SolverChoice choice) {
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
  options.solver = choice;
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
  state.counters["nlp_ms"] = result.solve_time_ms;
}

RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
}

BENCHMARK_CAPTURE(SolveProblem, PExp_scenario_sqp, BenchmarkConstraint::kExp, Method(RobustMethodKind::kScenario, 0),
                  SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_scenario_ipopt, BenchmarkConstraint::kExp, Method(RobustMethodKind::kScenario, 0),
                  SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PBox_scenario_sqp, BenchmarkConstraint::kBox, Method(RobustMethodKind::kScenario, 0),
                  SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PBox_scenario_ipopt, BenchmarkConstraint::kBox, Method(RobustMethodKind::kScenario, 0),
                  SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_gradient_sqp, BenchmarkConstraint::kExp, Method(RobustMethodKind::kGradient, 0.1),
                  SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_gradient_ipopt, BenchmarkConstraint::kExp, Method(RobustMethodKind::kGradient, 0.1),
                  SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_kernel_sqp, BenchmarkConstraint::kExp, Method(RobustMethodKind::kKernel, 0.1),
                  SolverChoice::kSqp)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SolveProblem, PExp_kernel_ipopt, BenchmarkConstraint::kExp, Method(RobustMethodKind::kKernel, 0.1),
                  SolverChoice::kIpopt)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace drc::bench

BENCHMARK_MAIN();
