#pragma once

// The loop the step benchmarks time: whole 20-step closed loops of one
// controller from x0 = (10, 0) on the paper's plant A + 0.1 I, restarted
// (untimed) after each loop, so that warm starts are measured as a control
// loop sees them.

#include <vector>

#include <benchmark/benchmark.h>

#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/tube_controller.h"

namespace drc::bench {

inline constexpr int kStepsPerLoop = 20;

/// The steps' wall times and verdicts.
struct StepTimes {
  std::vector<double> all_ms;   ///< every step
  std::vector<double> warm_ms;  ///< all but the first (cold) step of each loop
  int failed_steps = 0;         ///< steps not ending optimal
  double mean_iterations = 0;   ///< the backend's iterations per step
};

/// The controller of `spec` over `scenario_count` sampled error scenarios
/// (40 steps, seed 1); reports a failure to `state` and returns null.
std::unique_ptr<TubeController> BenchmarkController(benchmark::State& state, const ClosedLoopSpec& spec,
                                                    int scenario_count);

/// Runs one step per benchmark iteration; false (reported to `state`) when
/// a step fails with an error.
bool TimeClosedLoopSteps(benchmark::State& state, const ClosedLoopSpec& spec, TubeController* controller,
                         StepTimes* times);

}  // namespace drc::bench
