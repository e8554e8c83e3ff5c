#pragma once

// The request/response model of drcd's persistent controllers and
// closed-loop experiments (api/openapi.yaml: ControllerCreateRequest,
// Controller, StepRequest, StepResponse, ResetRequest,
// ExperimentCreateRequest, Experiment, ClosedLoopResult). Plain data like
// api/model.h, whose constraint, method and solve-option models it reuses;
// the JSON codec is api/controller_codec.h.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "api/model.h"

namespace drc::api {

/// {"A": n x n, "B": n x m}: x+ = A x + B u + w.
struct SystemSpec {
  Matrix A;  ///< n x n
  Matrix B;  ///< n x m
};

/// {"Q": n x n, "R": m x m}: the stage cost x'Qx + u'Ru.
struct CostSpec {
  Matrix Q;
  Matrix R;
};

/// {"constraint": .., "method": ..}: C(z_i, e) <= 0 robustified over the
/// error scenarios e; x and xi of the constraint both have the state dimension.
struct StateConstraintSpec {
  ConstraintSpec constraint;
  MethodSpec method;
};

/// {"lower": [..], "upper": [..]}: bounds on u; an empty side (absent on
/// the wire) is unbounded.
struct InputBoundsSpec {
  Vector lower;
  Vector upper;
};

/// {"covariance": n x n}: w ~ N(0, covariance).
struct GaussianNoiseSpec {
  Matrix covariance;
};
/// {"samples": rows of n}: w drawn with replacement from the rows.
struct BootstrapNoiseSpec {
  Matrix samples;
};
/// The disturbance w the error scenarios sample (one of the two forms).
using NoiseSpec = std::variant<GaussianNoiseSpec, BootstrapNoiseSpec>;

/// {"count": N_s}: sample N_s error trajectories.
struct ScenarioCountSpec {
  int count = 0;
};
/// {"level": p, "beta": beta, "bound": .., "dimension": d}: sample as many
/// trajectories as the scenario bound asks for.
struct ScenarioLevelSpec {
  double level = 0.85;
  double beta = 0.15;
  std::string bound = "simplified";  ///< simplified|exact
  int dimension = 0;                 ///< d of the bound; 0 means n
};
/// {"error_samples": rows of n}: these error scenarios, used as given for
/// every step (controllers only; experiments sample their own per run).
struct ScenarioSamplesSpec {
  Matrix error_samples;
};
/// The offline error scenarios (one of the three forms).
using ScenarioSourceSpec = std::variant<ScenarioCountSpec, ScenarioLevelSpec, ScenarioSamplesSpec>;

/// {"concentration": .., "alpha": .., "resamples": .., "floor": ..,
/// "ceiling": .., "model_samples": ..}: the online radius's settings, each
/// optional with the default below.
struct OnlineRadiusSpec {
  std::string concentration = "bootstrap";  ///< lemma1|bootstrap
  double alpha = 0.15;     ///< the concentration's level, in (0, 1)
  int resamples = 200;     ///< bootstrap resamples, 1..10000
  double floor = 0.001;    ///< smallest radius, >= 0 (> 0 with a kernel constraint)
  double ceiling = 1;      ///< largest radius, >= floor
  int model_samples = 200;  ///< draws of the model's noise compared with the window, 2..1000
};

/// {"min_window": ..}: the scenario refresh's settings.
struct ScenarioRefreshSpec {
  int min_window = 10;  ///< below it the pool is padded with model draws (shifted by the residuals' mean); 1..window
};

/// {"mode": .., "window": .., "radius": {..}, "refresh": {..}}: online
/// adaptation of the radius and the scenarios (solvers/mpc/tube_adaptation.h).
struct AdaptationSpec {
  std::string mode = "off";  ///< off|auto|radius|refresh|radius_and_refresh
  int window = 50;           ///< residuals kept, 2..2000
  OnlineRadiusSpec radius;
  ScenarioRefreshSpec refresh;
};

/// What a step's adaptation used: "adaptation" of a StepResponse.
struct AdaptationReportModel {
  Vector radius;                        ///< per state constraint (0 for the scenario method)
  double shift = 0;                     ///< MMD_hat(model noise draws, window)
  double concentration = 0;             ///< the online radius's concentration term (0 without it)
  std::string scenario_source = "model";  ///< model|mixed|residuals
  int window = 0;                       ///< residuals in the window
};

/// The body shared by a controller and an experiment: everything that
/// defines the tube MPC controller. On the wire these are top-level fields of
/// both requests.
struct ControllerBodySpec {
  SystemSpec system;  ///< the model (A, B)
  CostSpec cost;      ///< Q, R
  int horizon = 10;                                ///< N, 1..200
  std::vector<StateConstraintSpec> constraints;    ///< may be empty
  std::optional<InputBoundsSpec> input_bounds;     ///< absent: unbounded
  NoiseSpec noise;                                 ///< required, even with error_samples (contract)
  ScenarioSourceSpec scenarios;                    ///< count | level | error_samples
  Vector initial_state;                            ///< x(0) = z(0), length n
  std::uint64_t seed = 1;                          ///< of the scenario draws
  bool stationary = false;                         ///< tighten every stage with the last step's scenarios
  SolveOptionsSpec options;                        ///< the solver options of every step
  std::optional<AdaptationSpec> adaptation;        ///< absent: off
};

// ---- controllers -----------------------------------------------------------

/// POST /v1/controllers.
struct ControllerCreateRequest {
  ControllerBodySpec controller;  ///< the top-level controller fields
  /// Default deadline of this controller's steps in milliseconds (1..3600000).
  std::optional<std::int64_t> deadline_ms;
};

/// The Controller schema: what create, GET /v1/controllers/{id} and reset
/// return (and each entry of the list).
struct ControllerView {
  std::string id;    ///< the daemon's id
  Matrix gain_K;      ///< m x n, u = K x
  Matrix terminal_P;  ///< n x n; optional on the wire (empty: absent)
  int scenario_count = 0;   ///< N_s
  int state_dimension = 0;  ///< n
  int input_dimension = 0;  ///< m
  int horizon = 0;          ///< N
  std::int64_t step = 0;  ///< the next step's k
  Vector nominal_state;   ///< z(k); optional on the wire (empty: absent)
};

/// {"controllers": [..]}: GET /v1/controllers.
struct ControllerList {
  std::vector<ControllerView> controllers;  ///< oldest first
};

/// POST /v1/controllers/{id}/step.
struct StepRequest {
  Vector x;  ///< the measured state x(k)
};

/// The answer of one step.
struct StepResponse {
  std::int64_t step = 0;     ///< k of this step
  Vector u;                  ///< K (x - z) + v_0
  Vector v;                  ///< v_0
  Vector nominal_state;      ///< z(k)
  Matrix predicted_nominal;  ///< (N + 1) x n, z_0 = z(k) .. z_N
  std::string status;        ///< optimal|infeasible|iteration_limit|time_limit|numerical_error|cancelled
  bool fallback = false;     ///< the solve failed and v_0 comes from the shifted previous plan
  double solve_time_ms = 0;  ///< wall time of the solve
  int iterations = 0;        ///< the answering backend's iterations
  double objective = 0;      ///< NaN travels as null
  std::string solver = "ipopt";  ///< sqp|ipopt: the backend that answered
  double kkt_residual = 0;   ///< the KKT residual it reached; NaN travels as null
  std::optional<AdaptationReportModel> adaptation;  ///< absent when adaptation is off
};

/// POST /v1/controllers/{id}/reset.
struct ResetRequest {
  Vector initial_state;  ///< x(0) = z(0)
};

// ---- experiments -----------------------------------------------------------

/// {"mismatch_lambda": .., "mismatch_pattern": D, "B": B_p, "noise": w_p}:
/// the simulated plant x+ = (A + lambda D) x + B_p u + w_p.
struct PlantSpec {
  double mismatch_lambda = 0;       ///< lambda
  Matrix mismatch_pattern;          ///< n x n; empty (absent) means the identity
  Matrix B;                         ///< n x m; empty (absent) means the model's B
  std::optional<NoiseSpec> noise;   ///< absent: the model's noise
};

/// POST /v1/experiments: a controller body (its scenarios are a count or a
/// level, never error_samples) plus the plant and the run sizes.
struct ExperimentCreateRequest {
  ControllerBodySpec controller;  ///< the top-level controller fields
  PlantSpec plant;                ///< the simulated plant
  int runs = 1;   ///< R >= 1
  int steps = 1;  ///< T in 1..99999, T + horizon <= 100000
};

/// The TrajectorySample schema: what an experiment keeps of its runs'
/// trajectories to draw, a bounded sample of the first runs.
struct TrajectorySampleModel {
  std::vector<int> runs;   ///< the sampled runs' indices, ascending
  int stride = 1;          ///< rows are k = 0, stride, 2 stride, ..
  std::vector<Matrix> states;   ///< per sampled run: rows x(k), n each
  std::vector<Matrix> nominal;  ///< per sampled run: rows z(k), n each
  std::vector<Matrix> inputs;   ///< per sampled run: rows u(k) (k < T), m each
};

/// Runs of an experiment whose trajectories its result keeps: runs 0..4.
inline constexpr int kTrajectorySampleRuns = 5;
/// Numbers of one sampled run's states, nominal states and inputs together
/// at most (a longer run is thinned by a stride): 5 runs hold at most 100000.
inline constexpr int kTrajectorySampleValuesPerRun = 20000;

/// The ClosedLoopResult schema: the aggregate over the finished runs.
struct ClosedLoopResultModel {
  int runs = 0;                       ///< runs aggregated
  int steps = 0;                      ///< T
  double satisfaction = 0;            ///< fraction of (run, step) pairs with every constraint met
  double standard_error = 0;          ///< of satisfaction across runs
  Vector satisfaction_by_constraint;  ///< per constraint
  Vector satisfaction_by_step;  ///< length T
  double mean_cost = 0;         ///< NaN travels as null
  double cost_standard_error = 0;  ///< of mean_cost; NaN travels as null
  int failed_steps = 0;            ///< steps whose solve was not optimal
  double solve_time_p50_ms = 0;    ///< median step solve time
  double solve_time_p99_ms = 0;    ///< 99th percentile
  /// With adaptation (else empty, absent on the wire), length T: the mean
  /// over runs of each step's radius (the mean over the constraints that
  /// have one) ...
  Vector radius_by_step;
  /// ... and the fraction of runs whose step drew its scenarios from the
  /// observed residuals (source mixed or residuals).
  Vector refreshed_by_step;
  /// The sampled trajectories; absent until a run of the sample finished.
  std::optional<TrajectorySampleModel> trajectories;
};

/// The Problem schema (RFC 9457 problem details), as an experiment's error.
struct ProblemDetails {
  std::string type;      ///< urn:drc:problem:...
  std::string title;     ///< the same for every occurrence of the type
  int status = 500;      ///< HTTP status, 400..599
  std::string detail;    ///< what went wrong here
  std::optional<std::string> field;     ///< JSON pointer into the request
  std::optional<std::string> instance;  ///< the request id
};

/// The Experiment schema: GET /v1/experiments/{id}.
struct ExperimentView {
  std::string id;                 ///< the daemon's id
  std::string status = "queued";  ///< queued|running|done|failed|cancelled
  double progress = 0;            ///< runs_done / runs
  int runs = 1;       ///< runs requested
  int runs_done = 0;  ///< runs finished
  int steps = 1;      ///< T
  std::optional<ClosedLoopResultModel> result;  ///< absent until a run finished
  std::optional<ProblemDetails> error;          ///< why it failed
};

/// {"experiments": [..]}: GET /v1/experiments.
struct ExperimentList {
  std::vector<ExperimentView> experiments;  ///< oldest first
};

/// One finished run of an experiment as a worker reports it and the daemon
/// stores it (not part of the HTTP contract): enough to aggregate, plus the
/// trajectories when asked for.
struct ClosedLoopRunModel {
  int run = 0;  ///< 0-based run index
  /// satisfied[k - 1][c]: C_c(x(k)) <= 0 for k = 1..T; T rows of one entry per constraint.
  std::vector<std::vector<bool>> satisfied;
  double cost = 0;            ///< sum over k < T of x'Qx + u'Ru
  int failed_steps = 0;       ///< steps whose solve was not optimal
  Vector solve_time_ms;       ///< one per step
  Matrix states;              ///< (T + 1) x n, or empty when not asked for
  Matrix nominal;             ///< (T + 1) x n, or empty
  Matrix inputs;              ///< T x m, or empty
  /// With adaptation (else empty): one per step, the radius (mean over the
  /// constraints that have one) ...
  Vector radius;
  /// ... and 1 when the step's scenarios came from the residuals, else 0.
  Vector refreshed;
  /// states, nominal and inputs hold rows k = 0, stride, 2 stride, ..
  /// (thinned to a number budget; 1: every step).
  int trajectory_stride = 1;
};

}  // namespace drc::api
