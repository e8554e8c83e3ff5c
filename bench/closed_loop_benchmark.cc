// The wall time of `drc experiment table1`: one iteration is one closed-loop
// run of the paper's experiment (offline scenario sampling, controller
// set-up and T = 20 steps against the plant A + 0.1 I), for each method at
// the table's default radius 0.1. The whole table is about
// runs x 2 lambdas x (the sum of the three per-run times).
#include <benchmark/benchmark.h>

#include "solvers/mpc/paper_experiment.h"

namespace drc::bench {
namespace {

void PaperClosedLoopRun(benchmark::State& state, RobustMethodKind kind) {
  PaperExperiment experiment;
  experiment.method = kind;
  experiment.epsilon = kind == RobustMethodKind::kScenario ? 0 : 0.1;
  experiment.lambda = 0.1;
  experiment.runs = 1000000;  // only bounds the run index; each iteration is one run
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  if (!spec.ok()) {
    state.SkipWithError(spec.status().ToString().c_str());
    return;
  }
  int run = 0;
  for (auto _ : state) {
    StatusOr<ClosedLoopRun> result = SimulateClosedLoopRun(*spec, run++);
    if (!result.ok()) {
      state.SkipWithError(result.status().ToString().c_str());
      return;
    }
    benchmark::DoNotOptimize(result->cost);
  }
}

BENCHMARK_CAPTURE(PaperClosedLoopRun, scenario, RobustMethodKind::kScenario)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK_CAPTURE(PaperClosedLoopRun, gradient, RobustMethodKind::kGradient)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK_CAPTURE(PaperClosedLoopRun, kernel, RobustMethodKind::kKernel)->Unit(benchmark::kMillisecond)->MinTime(10);

}  // namespace
}  // namespace drc::bench

BENCHMARK_MAIN();
