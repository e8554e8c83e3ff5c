#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"
#include "solvers/mpc/dare.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/mpc/lti_system.h"
#include "solvers/mpc/tube_adaptation.h"
#include "solvers/nlp/ipopt_solver.h"
#include "solvers/program/scenario_nlp.h"
#include "solvers/program/scenario_program.h"
#include "solvers/robust/robust_counterpart.h"
#include "solvers/robust/robust_method.h"

namespace drc {

/// One state constraint C(x, e) <= 0 of the plant (x and e both of the state
/// dimension n), robustified over the error scenarios by `method`.
struct StateConstraint {
  std::shared_ptr<const UncertainConstraint> constraint;
  RobustMethod method;
};

/// Everything that defines a tube MPC controller, except its scenarios.
struct TubeControllerSpec {
  LtiSystem system;
  QuadraticCost cost;
  int horizon = 10;                         ///< N >= 1
  std::vector<StateConstraint> constraints;  ///< applied to z_1..z_N
  Eigen::VectorXd input_lower;              ///< length m, or empty (unbounded)
  Eigen::VectorXd input_upper;
  /// Tighten every stage with the last stored step's scenarios instead of
  /// those of time k + i.
  bool stationary = false;
  Eigen::VectorXd initial_state;  ///< x(0) = z(0), length n
  /// The backend and its settings for every step's solve; with
  /// real_time_iterations > 0 the steps run in real-time mode (see
  /// ControlStep::status).
  SolverOptions options;
  /// Online adaptation of the radius and the scenarios (tube_adaptation.h);
  /// off by default.
  AdaptationOptions adaptation;
  /// The model's disturbance law, which the adaptation compares the
  /// observed residuals with and pads the refresh pool from; read only when
  /// adaptation is active.
  NoiseModel noise;
  /// The seed of the adaptation's draws (model samples, bootstrap, refresh).
  std::uint64_t adaptation_seed = 1;
};

/// The answer of one control step.
struct ControlStep {
  int step = 0;                          ///< k
  Eigen::VectorXd u;                     ///< applied input K (x - z) + v_0
  Eigen::VectorXd v;                     ///< v_0
  Eigen::VectorXd nominal_state;         ///< z(k)
  Eigen::MatrixXd predicted_nominal;     ///< (N + 1) x n: z_0 = z(k), ..., z_N
  /// The solve's verdict. In real-time mode (options.real_time_iterations
  /// > 0) a solve that used up its iterations (kIterationLimit) with a
  /// constraint violation <= kRealTimeFeasibility (IsRealTimeAnswer) is the
  /// step's answer: its
  /// v_0 is applied and kept as the plan, like an optimal one (fallback
  /// false), and the status stays kIterationLimit ("iteration_limit") with
  /// the kkt_residual it reached.
  SolveStatus status = SolveStatus::kOptimal;
  /// True when the solve failed (see `status`) and v_0 came from the
  /// fallback: the last optimal plan shifted by one stage, with the terminal
  /// law v = K z appended (the candidate of MPC's recursive-feasibility
  /// argument; failures in a row keep walking it), or v_0 = K z(k) when no
  /// plan exists yet; clipped to the tightened input bounds, and applied
  /// with the tube feedback. z(k+1) = A z(k) + B v_0 keeps the nominal
  /// consistent with the input actually applied.
  bool fallback = false;
  int iterations = 0;                    ///< the answering backend's iterations
  double solve_time_ms = 0;              ///< the whole solve (both backends under "auto")
  std::string solver = "ipopt";          ///< the backend that answered: "ipopt" or "sqp"
  double kkt_residual = 0;               ///< the KKT residual it reached
  /// The MPC cost of the plan on the expected states (incl. x(k)'Q x(k)).
  double objective = 0;
  /// The radius and the scenario source this step's solve used; inactive
  /// when adaptation is off.
  AdaptationReport adaptation;
};

/// The state of a controller that changes with each step (what a daemon
/// persists to resume it exactly).
struct TubeControllerState {
  int step = 0;                 ///< k
  Eigen::VectorXd nominal;      ///< z(k)
  bool has_plan = false;        ///< a previous solution exists
  NlpWarmStart plan;            ///< the previous solution (shifted at the next step)
  /// The observed residuals (capacity 0 and empty when adaptation is off).
  ResidualWindow window;
};

/// Tube-based stochastic MPC with indirect feedback (Hewing et al., as in
/// the experiments of Nemmour, Schölkopf, Zhu, L4DC 2021): LQR gain K and terminal weight P from the DARE, time-varying
/// tightening of the state constraints over the error scenarios, input bounds
/// tightened with the scenarios of K e, cost on the expected state. The NLP
/// is built once; each step updates its parameters and warm-starts the
/// backend (options.solver) from the shifted previous plan. Not thread-safe; one step at a time.
class TubeController {
 public:
  /// Validates the spec, solves the DARE, precomputes the robust
  /// counterparts and builds the NLP. `scenarios` must have dimension n.
  /// A bad input fails with kInvalidArgument naming the spec's member by its
  /// path (argument_path.h): "system.A", "cost.R", "horizon",
  /// "constraints[c].constraint", "constraints[c].method.epsilon" (and the
  /// counterpart's "constraints[c].scenarios", "constraints[c].method..."),
  /// "input_lower", "input_upper", "input_upper[i]" (below the lower bound),
  /// "initial_state", "scenarios" (wrong dimension), "options", or "system"
  /// when the DARE has no stabilizing solution; a step fails at
  /// "input_bounds" when the tube's feedback leaves no input.
  static StatusOr<std::unique_ptr<TubeController>> Create(TubeControllerSpec spec, ErrorScenarios scenarios);

  /// One control step at measurement `x` (length n). With adaptation on, the
  /// step first turns x into the newest residual of the window, then solves
  /// with the radius and scenarios TubeAdaptation::Decide gives for the
  /// window; a refreshed set whose tightening fails (input bounds narrower
  /// than its K e, a kernel basis it cannot build) is not used: the step
  /// runs on the offline scenarios and reports the source "model". A failed solve is a
  /// status in the answer with the documented fallback, never an error;
  /// errors are for bad input: "x" (wrong length, non-finite), or
  /// "input_bounds" (the bounds minus the tube's feedback K e are empty).
  StatusOr<ControlStep> Step(const Eigen::VectorXd& x);
  /// Starts again from x0: z(0) = x0, k = 0; the offline scenarios stay and
  /// the residual window is emptied (a new episode need not be the same
  /// plant). Fails at "x0" unless it has n finite entries.
  Status Reset(const Eigen::VectorXd& x0);

  const DareSolution& gains() const { return gains_; }
  const ErrorScenarios& scenarios() const { return scenarios_; }
  const TubeControllerSpec& spec() const { return spec_; }
  /// The current step state (for persistence).
  const TubeControllerState& state() const { return state_; }
  /// Restores a state saved from a controller of the same spec and scenarios;
  /// fails at "state" or "state.plan" when it does not fit.
  Status RestoreState(TubeControllerState state);
  /// The wall-clock limit of the following steps' solves, in seconds (> 0),
  /// e.g. a request's remaining deadline. Only ends solves that would run
  /// longer; the step then reports time_limit and falls back.
  void SetTimeLimit(double seconds) { spec_.options.time_limit_s = seconds; }
  /// The warm start a step makes of the last plan (state().plan, sized as
  /// this controller's NLP): `plan` one stage on, v_i = v_(i+1),
  /// z_i = z_(i+1), then the terminal law v_(N-1) = K z_N,
  /// z_N = (A + B K) z_N; each stage's rows (the dynamics into z_(i+1), the
  /// robust constraints on z_i, whose scenario time k + i was stage i + 1's)
  /// take the next stage's multipliers and auxiliaries (a kernel majorant's
  /// f0, beta, tau; a gradient epigraph), the bounds' multipliers follow
  /// their variables, and the last stage keeps its own (a warm start need
  /// only be close).
  NlpWarmStart ShiftedPlan(const NlpWarmStart& plan) const;

 private:
  TubeController() = default;
  Status Build();
  /// The counterparts (one per state constraint) for time t, built once.
  StatusOr<const std::vector<std::shared_ptr<const RobustCounterpart>>*> CounterpartsAt(int t);
  /// Stage i's state variables z_i.
  std::vector<int> StageVariables(int stage) const;
  /// Input bounds of v at time t: the bounds minus the extremes of K e^j(t).
  void InputBoundsAt(int t, Eigen::VectorXd* lower, Eigen::VectorXd* upper) const;
  int ScenarioTime(int stage) const;
  Status UpdateParameters(const Eigen::VectorXd& e0);
  /// Puts `decision`'s radii and scenarios (or the offline ones) in place;
  /// the robust rows follow at UpdateParameters.
  void ApplyAdaptation(TubeAdaptation::Decision decision);
  /// Back to the offline scenarios, keeping the adapted radii.
  void RevertRefresh();


  int VIndex(int stage) const { return stage * num_inputs_; }
  int ZIndex(int stage) const { return spec_.horizon * num_inputs_ + (stage - 1) * num_states_; }

  TubeControllerSpec spec_;
  ErrorScenarios scenarios_;
  DareSolution gains_;
  int num_states_ = 0;
  int num_inputs_ = 0;
  std::unique_ptr<ScenarioProgram> program_;
  std::unique_ptr<ScenarioNlp> nlp_;
  NlpBackend backend_;
  // Counterparts by scenario time, built once (all of them at Create).
  std::map<int, std::vector<std::shared_ptr<const RobustCounterpart>>> counterparts_;
  std::vector<int> robust_indices_;  // program constraint index of (stage, constraint)
  int first_dynamics_index_ = 0;     // program constraint index of the first dynamics row
  TubeControllerState state_;
  TubeAdaptation adaptation_;
  ErrorScenarios offline_scenarios_;  // a copy of the offline set, when the refresh may replace scenarios_
  bool refreshed_ = false;            // scenarios_ is a refreshed set
  bool robust_stale_ = false;         // the robust rows must be rebuilt from counterparts_
};

}  // namespace drc
