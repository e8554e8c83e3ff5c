#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/mpc/tube_controller.h"

namespace drc {

/// A closed-loop experiment: R independent runs of T steps of the tube
/// controller against a mismatched plant x+ = (A + lambda D) x + B_p u + w_p,
/// where the controller knows only its model (A, B) and `noise`.
struct ClosedLoopSpec {
  /// The controller's model, cost, constraints, methods; initial_state is x(0).
  TubeControllerSpec controller;
  /// The disturbance the offline scenarios sample (the controller's belief),
  /// and the plant's unless `plant_noise` is set.
  NoiseModel noise;
  /// The plant's own disturbance law w_p, n columns; unset means `noise`.
  std::optional<NoiseModel> plant_noise;
  /// The plant's input matrix B_p, n x m; empty means the model's B.
  Eigen::MatrixXd plant_input;
  int scenario_count = 34;    ///< N_s offline error trajectories per run
  double mismatch_lambda = 0; ///< the plant's A + lambda D
  /// D, n x n; empty means the identity (the plant A + lambda I).
  Eigen::MatrixXd mismatch_pattern;
  int runs = 10;
  int steps = 20;             ///< T
  std::uint64_t seed = 1;
};

/// One adaptive step as a closed loop keeps it.
struct AdaptationStepSummary {
  /// The mean radius over the constraints that have one (0 when none has).
  double radius = 0;
  ScenarioSource scenario_source = ScenarioSource::kModel;
};
/// The summary of `report`.
AdaptationStepSummary SummarizeAdaptation(const AdaptationReport& report);

/// What one run produced.
struct ClosedLoopRun {
  Eigen::MatrixXd states;    ///< (T + 1) x n realized states x(0..T)
  Eigen::MatrixXd nominal;   ///< (T + 1) x n nominal states z(0..T)
  Eigen::MatrixXd inputs;    ///< T x m applied inputs
  /// satisfied(k - 1, c): C_c(x(k)) <= 0 for k = 1..T (x(0) is given, not earned).
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> satisfied;
  double cost = 0;           ///< sum over k < T of x'Qx + u'Ru
  int failed_steps = 0;      ///< steps whose solve was not optimal
  std::vector<double> solve_time_ms;
  /// One per step when the controller adapts (else empty).
  std::vector<AdaptationStepSummary> adaptation;
};

/// The aggregate over runs.
struct ClosedLoopResult {
  int runs = 0;
  int steps = 0;
  /// Fraction of (run, step) pairs with every constraint satisfied.
  double satisfaction = 0;
  double standard_error = 0;             ///< of `satisfaction` across runs
  std::vector<double> satisfaction_by_constraint;
  std::vector<double> satisfaction_by_step;  ///< length T
  double mean_cost = 0;
  double cost_standard_error = 0;
  int failed_steps = 0;
  double solve_time_p50_ms = 0;
  double solve_time_p99_ms = 0;
  /// With adaptation (else empty), length T: the mean over runs of each
  /// step's radius (AdaptationStepSummary::radius) ...
  std::vector<double> radius_by_step;
  /// ... and the fraction of runs whose step used scenarios drawn from the
  /// observed residuals (source mixed or residuals).
  std::vector<double> refreshed_by_step;
};

/// Simulates run `run` (0-based) of `spec`: it draws its own offline
/// scenarios and plant noise from (seed, run) alone, so that every method
/// and mismatch sees the same draws (common random numbers) and runs can be
/// computed anywhere, in any order.
StatusOr<ClosedLoopRun> SimulateClosedLoopRun(const ClosedLoopSpec& spec, int run);

/// Aggregates finished runs (any subset, e.g. those done so far).
ClosedLoopResult AggregateClosedLoop(const std::vector<ClosedLoopRun>& runs);

/// All runs in order; `progress(done, total)` after each, if set.
StatusOr<ClosedLoopResult> EvaluateClosedLoop(const ClosedLoopSpec& spec,
                                              const std::function<void(int, int)>& progress = {},
                                              std::vector<ClosedLoopRun>* runs = nullptr);

}  // namespace drc
