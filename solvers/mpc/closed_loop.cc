#include "solvers/mpc/closed_loop.h"

#include <algorithm>
#include <cmath>

#include "common/percentile.h"
#include "solvers/mpc/simulated_plant.h"

namespace drc {

AdaptationStepSummary SummarizeAdaptation(const AdaptationReport& report) {
  AdaptationStepSummary summary;
  summary.scenario_source = report.scenario_source;
  double sum = 0;
  int count = 0;
  for (double radius : report.radius) {
    if (radius > 0) {
      sum += radius;
      ++count;
    }
  }
  summary.radius = count > 0 ? sum / count : 0;
  return summary;
}

StatusOr<ClosedLoopRun> SimulateClosedLoopRun(const ClosedLoopSpec& spec, int run) {
  if (spec.runs < 1 || spec.steps < 1) return Status::Invalid("/runs", "runs and steps must be at least 1");
  TubeControllerSpec model = spec.controller;
  // The adaptation compares with the controller's belief, and draws from a
  // stream of its own (purpose 2), so that with and without it the offline
  // scenarios and the plant noise are the same (common random numbers).
  model.noise = spec.noise;
  model.adaptation_seed = ClosedLoopStreamSeed(spec.seed, run, 2);
  StatusOr<DareSolution> gains = SolveDare(model.system, model.cost);
  if (!gains.ok()) return gains.status();
  // Offline: the run's own error scenarios, long enough for T + N.
  StatusOr<ErrorScenarios> scenarios =
      ErrorScenarios::Sample(gains->closed_loop, spec.noise,
                             ErrorScenarioOptions{spec.scenario_count, spec.steps + model.horizon,
                                                  ClosedLoopStreamSeed(spec.seed, run, 0)});
  if (!scenarios.ok()) return scenarios.status();
  StatusOr<std::unique_ptr<TubeController>> controller = TubeController::Create(model, std::move(*scenarios));
  if (!controller.ok()) return controller.status();
  TubeController& tube = **controller;
  return SimulatePlantRun(
      spec, run,
      [&tube](const Eigen::VectorXd& x, int) -> StatusOr<LoopControl> {
        StatusOr<ControlStep> step = tube.Step(x);
        if (!step.ok()) return step.status();
        return LoopControl{step->u, step->status == SolveStatus::kOptimal, step->solve_time_ms, tube.state().nominal,
                           step->adaptation};
      },
      tube.state().nominal);
}

ClosedLoopResult AggregateClosedLoop(const std::vector<ClosedLoopRun>& runs) {
  ClosedLoopResult result;
  result.runs = static_cast<int>(runs.size());
  if (runs.empty()) return result;
  result.steps = static_cast<int>(runs[0].satisfied.rows());
  const Eigen::Index constraints = runs[0].satisfied.cols();
  result.satisfaction_by_constraint.assign(static_cast<size_t>(constraints), 0);
  result.satisfaction_by_step.assign(static_cast<size_t>(result.steps), 0);
  std::vector<double> run_rates, costs, times;
  for (const ClosedLoopRun& run : runs) {
    double satisfied_steps = 0;
    for (int k = 0; k < result.steps; ++k) {
      const bool all = constraints == 0 || run.satisfied.row(k).all();
      satisfied_steps += all;
      result.satisfaction_by_step[static_cast<size_t>(k)] += all;
      for (Eigen::Index c = 0; c < constraints; ++c) result.satisfaction_by_constraint[static_cast<size_t>(c)] += run.satisfied(k, c);
    }
    run_rates.push_back(satisfied_steps / result.steps);
    costs.push_back(run.cost);
    result.failed_steps += run.failed_steps;
    times.insert(times.end(), run.solve_time_ms.begin(), run.solve_time_ms.end());
  }
  const double count = static_cast<double>(runs.size());
  // Runs are independent, steps within a run are not: the standard error
  // is that of the mean of the per-run rates.
  auto mean_and_error = [count](const std::vector<double>& values, double* mean, double* error) {
    double sum = 0, squares = 0;
    for (double v : values) sum += v;
    *mean = sum / count;
    for (double v : values) squares += (v - *mean) * (v - *mean);
    *error = count > 1 ? std::sqrt(squares / (count - 1) / count) : 0;
  };
  mean_and_error(run_rates, &result.satisfaction, &result.standard_error);
  mean_and_error(costs, &result.mean_cost, &result.cost_standard_error);
  for (double& value : result.satisfaction_by_constraint) value /= count * result.steps;
  for (double& value : result.satisfaction_by_step) value /= count;
  if (!runs[0].adaptation.empty()) {
    result.radius_by_step.assign(static_cast<size_t>(result.steps), 0);
    result.refreshed_by_step.assign(static_cast<size_t>(result.steps), 0);
    for (const ClosedLoopRun& run : runs) {
      for (size_t k = 0; k < run.adaptation.size() && k < result.radius_by_step.size(); ++k) {
        result.radius_by_step[k] += run.adaptation[k].radius / count;
        result.refreshed_by_step[k] += (run.adaptation[k].scenario_source != ScenarioSource::kModel) / count;
      }
    }
  }
  result.solve_time_p50_ms = Percentile(times, 0.5);
  result.solve_time_p99_ms = Percentile(times, 0.99);
  return result;
}

StatusOr<ClosedLoopResult> EvaluateClosedLoop(const ClosedLoopSpec& spec, const std::function<void(int, int)>& progress,
                                              std::vector<ClosedLoopRun>* runs) {
  std::vector<ClosedLoopRun> done;
  for (int run = 0; run < spec.runs; ++run) {
    StatusOr<ClosedLoopRun> result = SimulateClosedLoopRun(spec, run);
    if (!result.ok()) return result.status();
    done.push_back(std::move(*result));
    if (progress) progress(run + 1, spec.runs);
  }
  ClosedLoopResult result = AggregateClosedLoop(done);
  if (runs != nullptr) *runs = std::move(done);
  return result;
}

}  // namespace drc
