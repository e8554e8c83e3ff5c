#include "solvers/mpc/closed_loop.h"

#include <algorithm>
#include <cmath>

namespace drc {
namespace {

// Independent streams for (seed, run, purpose) by SplitMix64 mixing, so
// neighbouring seeds or runs do not share engine states.
std::uint64_t StreamSeed(std::uint64_t seed, int run, int purpose) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(run) * 0xBF58476D1CE4E5B9ull +
                    static_cast<std::uint64_t>(purpose) * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t index = static_cast<size_t>(std::ceil(fraction * static_cast<double>(values.size()))) - 1;
  return values[std::min(index, values.size() - 1)];
}

}  // namespace

StatusOr<ClosedLoopRun> SimulateClosedLoopRun(const ClosedLoopSpec& spec, int run) {
  if (spec.runs < 1 || spec.steps < 1) return Status::Invalid("/runs", "runs and steps must be at least 1");
  const TubeControllerSpec& model = spec.controller;
  StatusOr<DareSolution> gains = SolveDare(model.system, model.cost);
  if (!gains.ok()) return gains.status();
  const int n = static_cast<int>(model.system.A.rows()), m = static_cast<int>(model.system.B.cols());
  // Offline: the run's own error scenarios, long enough for T + N.
  StatusOr<ErrorScenarios> scenarios =
      ErrorScenarios::Sample(gains->closed_loop, spec.noise,
                             ErrorScenarioOptions{spec.scenario_count, spec.steps + model.horizon,
                                                  StreamSeed(spec.seed, run, 0)});
  if (!scenarios.ok()) return scenarios.status();
  // The plant's noise w(0..T-1): a single "trajectory" through a zero
  // closed loop is exactly a sequence of independent draws.
  const NoiseModel& plant_noise = spec.plant_noise.has_value() ? *spec.plant_noise : spec.noise;
  StatusOr<ErrorScenarios> noise = ErrorScenarios::Sample(Eigen::MatrixXd::Zero(n, n), plant_noise,
                                                          ErrorScenarioOptions{1, spec.steps, StreamSeed(spec.seed, run, 1)});
  if (!noise.ok()) return spec.plant_noise.has_value() ? noise.status().WithFieldPrefix("/plant") : noise.status();
  StatusOr<std::unique_ptr<TubeController>> controller = TubeController::Create(model, std::move(*scenarios));
  if (!controller.ok()) return controller.status();

  const Eigen::MatrixXd pattern =
      spec.mismatch_pattern.size() == 0 ? Eigen::MatrixXd::Identity(n, n) : spec.mismatch_pattern;
  if (pattern.rows() != n || pattern.cols() != n || !pattern.allFinite()) {
    return Status::Invalid("/plant/mismatch_pattern", "must be a finite " + std::to_string(n) + " x " +
                                                          std::to_string(n) + " matrix");
  }
  const Eigen::MatrixXd plant_a = model.system.A + spec.mismatch_lambda * pattern;
  const Eigen::MatrixXd plant_b = spec.plant_input.size() == 0 ? model.system.B : spec.plant_input;
  if (plant_b.rows() != n || plant_b.cols() != m || !plant_b.allFinite()) {
    return Status::Invalid("/plant/B", "must be a finite " + std::to_string(n) + " x " + std::to_string(m) + " matrix");
  }
  ClosedLoopRun out;
  out.states.resize(spec.steps + 1, n);
  out.nominal.resize(spec.steps + 1, n);
  out.inputs.resize(spec.steps, m);
  out.satisfied.resize(spec.steps, static_cast<Eigen::Index>(model.constraints.size()));
  Eigen::VectorXd x = model.initial_state;
  out.states.row(0) = x.transpose();
  out.nominal.row(0) = (*controller)->state().nominal.transpose();
  const Eigen::VectorXd no_error = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < spec.steps; ++k) {
    StatusOr<ControlStep> step = (*controller)->Step(x);
    if (!step.ok()) return step.status();
    if (step->status != SolveStatus::kOptimal) ++out.failed_steps;
    out.solve_time_ms.push_back(step->solve_time_ms);
    out.cost += x.dot(model.cost.Q * x) + step->u.dot(model.cost.R * step->u);
    out.inputs.row(k) = step->u.transpose();
    x = plant_a * x + plant_b * step->u + noise->At(k + 1).row(0).transpose();
    out.states.row(k + 1) = x.transpose();
    out.nominal.row(k + 1) = (*controller)->state().nominal.transpose();
    for (size_t c = 0; c < model.constraints.size(); ++c) {
      out.satisfied(k, static_cast<Eigen::Index>(c)) = model.constraints[c].constraint->Eval(x, no_error) <= 0;
    }
  }
  return out;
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
