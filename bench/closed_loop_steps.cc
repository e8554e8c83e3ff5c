#include "bench/closed_loop_steps.h"

#include <chrono>

namespace drc::bench {

std::unique_ptr<TubeController> BenchmarkController(benchmark::State& state, const ClosedLoopSpec& spec,
                                                    int scenario_count) {
  StatusOr<DareSolution> gains = SolveDare(spec.controller.system, spec.controller.cost);
  if (!gains.ok()) {
    state.SkipWithError(gains.status().ToString().c_str());
    return nullptr;
  }
  StatusOr<ErrorScenarios> scenarios =
      ErrorScenarios::Sample(gains->closed_loop, spec.noise, ErrorScenarioOptions{scenario_count, 40, 1});
  if (!scenarios.ok()) {
    state.SkipWithError(scenarios.status().ToString().c_str());
    return nullptr;
  }
  StatusOr<std::unique_ptr<TubeController>> controller = TubeController::Create(spec.controller, *scenarios);
  if (!controller.ok()) {
    state.SkipWithError(controller.status().ToString().c_str());
    return nullptr;
  }
  return std::move(*controller);
}

bool TimeClosedLoopSteps(benchmark::State& state, const ClosedLoopSpec& spec, TubeController* controller,
                         StepTimes* times) {
  const Eigen::Vector2d x0(10, 0);
  Eigen::VectorXd x = x0;
  const Eigen::MatrixXd plant = spec.controller.system.A + 0.1 * Eigen::MatrixXd::Identity(2, 2);
  int k = 0;
  double iterations = 0;
  for (auto _ : state) {
    if (k == kStepsPerLoop) {
      state.PauseTiming();
      (void)controller->Reset(x0);
      x = x0;
      k = 0;
      state.ResumeTiming();
    }
    const auto start = std::chrono::steady_clock::now();
    StatusOr<ControlStep> step = controller->Step(x);
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!step.ok()) {
      state.SkipWithError(step.status().ToString().c_str());
      return false;
    }
    if (step->status != SolveStatus::kOptimal) ++times->failed_steps;
    iterations += step->iterations;
    times->all_ms.push_back(elapsed_ms);
    if (k > 0) times->warm_ms.push_back(elapsed_ms);
    x = plant * x + spec.controller.system.B * step->u;
    ++k;
  }
  times->mean_iterations = times->all_ms.empty() ? 0 : iterations / static_cast<double>(times->all_ms.size());
  return true;
}

}  // namespace drc::bench
