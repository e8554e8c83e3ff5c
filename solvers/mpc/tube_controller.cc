#include "solvers/mpc/tube_controller.h"

#include <cmath>
#include <limits>

#include "solvers/constraints/linear_constraint.h"
#include "solvers/mpc/argument_path.h"
#include "solvers/robust/robust_counterpart.h"

namespace drc {
namespace {

constexpr int kMaxHorizon = 200;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// spec.constraints[c] and one of its members.
std::string ConstraintArgument(size_t c, const char* member = "") {
  const std::string element = ArgumentElement("constraints", c);
  return *member == '\0' ? element : ArgumentMember(element, member);
}

}  // namespace

StatusOr<std::unique_ptr<TubeController>> TubeController::Create(TubeControllerSpec spec,
                                                                 ErrorScenarios scenarios) {
  // The system and cost checks name "/system/A", "/cost/Q": spec.system.A, spec.cost.Q.
  DRC_RETURN_IF_ERROR(NestedArgument(ValidateLtiSystem(spec.system), ""));
  const int n = static_cast<int>(spec.system.A.rows()), m = static_cast<int>(spec.system.B.cols());
  DRC_RETURN_IF_ERROR(NestedArgument(ValidateCost(spec.cost, n, m), ""));
  if (spec.horizon < 1 || spec.horizon > kMaxHorizon) {
    return Status::Invalid("horizon", "must be between 1 and " + std::to_string(kMaxHorizon));
  }
  for (size_t c = 0; c < spec.constraints.size(); ++c) {
    const StateConstraint& state_constraint = spec.constraints[c];
    if (state_constraint.constraint == nullptr) return Status(StatusCode::kInternal, "no constraint");
    if (state_constraint.constraint->num_decision() != n || state_constraint.constraint->num_uncertain() != n) {
      return Status::Invalid(ConstraintArgument(c, "constraint"),
                             "must be over the " + std::to_string(n) + " states and their errors");
    }
    DRC_RETURN_IF_ERROR(NestedArgument(state_constraint.method.Validate(n), ConstraintArgument(c, "method")));
  }
  if (spec.input_lower.size() == 0) spec.input_lower = Eigen::VectorXd::Constant(m, -kInfinity);
  if (spec.input_upper.size() == 0) spec.input_upper = Eigen::VectorXd::Constant(m, kInfinity);
  if (spec.input_lower.size() != m) return Status::Invalid("input_lower", "must have one entry per input");
  if (spec.input_upper.size() != m) return Status::Invalid("input_upper", "must have one entry per input");
  for (int i = 0; i < m; ++i) {
    if (std::isnan(spec.input_lower[i]) || std::isnan(spec.input_upper[i]) ||
        spec.input_lower[i] > spec.input_upper[i]) {
      return Status::Invalid(ArgumentElement("input_upper", static_cast<size_t>(i)), "must be at least the lower bound");
    }
  }
  if (spec.initial_state.size() != n || !spec.initial_state.allFinite()) {
    return Status::Invalid("initial_state", "must be " + std::to_string(n) + " finite numbers");
  }
  if (scenarios.count() < 1 || scenarios.dimension() != n) {
    return Status::Invalid("scenarios", "the error scenarios must have the state dimension " + std::to_string(n));
  }
  if (Status valid = spec.options.Validate(); !valid.ok()) return Status::Invalid("options", valid.message());

  StatusOr<DareSolution> gains = SolveDare(spec.system, spec.cost);
  if (!gains.ok()) return NestedArgument(gains.status(), "");
  std::unique_ptr<TubeController> controller(new TubeController());
  controller->spec_ = std::move(spec);
  controller->scenarios_ = std::move(scenarios);
  controller->gains_ = std::move(*gains);
  controller->num_states_ = n;
  controller->num_inputs_ = m;
  controller->state_.nominal = controller->spec_.initial_state;
  if (controller->spec_.adaptation.active()) {
    const TubeControllerSpec& built = controller->spec_;
    std::vector<RobustMethod> methods;
    for (size_t c = 0; c < built.constraints.size(); ++c) {
      methods.push_back(built.constraints[c].method);
      // A kernel majorant's norm is unpriced at radius 0 (see RobustMethod).
      if (built.adaptation.uses_radius() && methods.back().kind == RobustMethodKind::kKernel &&
          !(built.adaptation.radius.floor > 0)) {
        return Status::Invalid("adaptation.radius.floor", "must be > 0 with a kernel constraint (constraints[" +
                                                              std::to_string(c) + "])");
      }
    }
    StatusOr<TubeAdaptation> adaptation =
        TubeAdaptation::Create(built.adaptation, built.noise, controller->scenarios_, methods,
                               controller->gains_.closed_loop, built.adaptation_seed);
    if (!adaptation.ok()) return adaptation.status();
    controller->adaptation_ = std::move(*adaptation);
    controller->state_.window = ResidualWindow::Empty(built.adaptation.window, n, m);
    if (built.adaptation.uses_refresh()) controller->offline_scenarios_ = controller->scenarios_;
  }
  DRC_RETURN_IF_ERROR(controller->Build());
  return controller;
}

int TubeController::ScenarioTime(int stage) const {
  if (spec_.stationary) return scenarios_.steps();
  return std::min(state_.step + stage, scenarios_.steps());
}

std::vector<int> TubeController::StageVariables(int stage) const {
  std::vector<int> variables;
  for (int r = 0; r < num_states_; ++r) variables.push_back(ZIndex(stage) + r);
  return variables;
}

StatusOr<const std::vector<std::shared_ptr<const RobustCounterpart>>*> TubeController::CounterpartsAt(int t) {
  auto found = counterparts_.find(t);
  if (found != counterparts_.end()) return &found->second;
  std::vector<std::shared_ptr<const RobustCounterpart>> built;
  for (size_t c = 0; c < spec_.constraints.size(); ++c) {
    StatusOr<RobustCounterpart> counterpart = RobustCounterpart::Create(
        spec_.constraints[c].constraint, scenarios_.At(t), spec_.constraints[c].method);
    if (!counterpart.ok()) return NestedArgument(counterpart.status(), ConstraintArgument(c));
    built.push_back(std::make_shared<const RobustCounterpart>(std::move(*counterpart)));
  }
  return &counterparts_.emplace(t, std::move(built)).first->second;
}

void TubeController::InputBoundsAt(int t, Eigen::VectorXd* lower, Eigen::VectorXd* upper) const {
  // u = K e + v within [lower, upper] for every scenario e^j(t).
  const Eigen::MatrixXd feedback = scenarios_.At(t) * gains_.K.transpose();  // N_s x m
  *lower = spec_.input_lower - feedback.colwise().minCoeff().transpose();
  *upper = spec_.input_upper - feedback.colwise().maxCoeff().transpose();
}

Status TubeController::Build() {
  const int n = num_states_, m = num_inputs_, horizon = spec_.horizon;
  const int num_variables = horizon * (m + n);
  program_ = std::make_unique<ScenarioProgram>(num_variables);

  // 0.5 w'Hw with H = 2 blockdiag(R.., Q.., P); the linear part follows e0.
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(num_variables, num_variables);
  for (int i = 0; i < horizon; ++i) hessian.block(VIndex(i), VIndex(i), m, m) = 2 * spec_.cost.R;
  for (int i = 1; i <= horizon; ++i) {
    hessian.block(ZIndex(i), ZIndex(i), n, n) = 2 * (i < horizon ? spec_.cost.Q : gains_.P);
  }
  DRC_RETURN_IF_ERROR(program_->SetQuadraticObjective(hessian, Eigen::VectorXd::Zero(num_variables), 0));

  // z_{i+1} - A z_i - B v_i = 0; for i = 0 the right-hand side A z(k) is
  // set at each step.
  first_dynamics_index_ = 0;
  for (int i = 0; i < horizon; ++i) {
    for (int r = 0; r < n; ++r) {
      std::vector<int> variables = {ZIndex(i + 1) + r};
      std::vector<double> coefficients = {1};
      for (int c = 0; c < m; ++c) {
        variables.push_back(VIndex(i) + c);
        coefficients.push_back(-spec_.system.B(r, c));
      }
      if (i > 0) {
        for (int c = 0; c < n; ++c) {
          variables.push_back(ZIndex(i) + c);
          coefficients.push_back(-spec_.system.A(r, c));
        }
      }
      auto row = LinearConstraint::CreatePlain(
          Eigen::Map<Eigen::VectorXd>(coefficients.data(), static_cast<Eigen::Index>(coefficients.size())), 0);
      if (!row.ok()) return row.status();
      DRC_RETURN_IF_ERROR(program_->AddPlainConstraint(std::move(*row), variables, /*equality=*/true));
    }
  }
  // The offline work: every time step's counterparts (kernel bases, linear
  // closed forms) now, so that steps only solve.
  // Stages start at i = 1, and e(0) = 0 carries no information.
  for (int t = spec_.stationary ? scenarios_.steps() : std::min(1, scenarios_.steps()); t <= scenarios_.steps(); ++t) {
    StatusOr<const std::vector<std::shared_ptr<const RobustCounterpart>>*> built = CounterpartsAt(t);
    if (!built.ok()) return built.status();
  }
  robust_indices_.clear();
  for (int i = 1; i <= horizon; ++i) {
    for (const auto& counterpart : counterparts_.at(ScenarioTime(i))) {
      robust_indices_.push_back(static_cast<int>(program_->constraints().size()));
      DRC_RETURN_IF_ERROR(program_->AddRobustConstraint(counterpart, StageVariables(i)));
    }
  }
  nlp_ = std::make_unique<ScenarioNlp>(*program_);
  return Status();
}

Status TubeController::UpdateParameters(const Eigen::VectorXd& e0) {
  const int n = num_states_, m = num_inputs_, horizon = spec_.horizon;
  const Eigen::MatrixXd& phi = gains_.closed_loop;
  const Eigen::MatrixXd& q = spec_.cost.Q;
  const Eigen::MatrixXd& r = spec_.cost.R;
  // Expected state xbar_i = z_i + Phi^i e0, input ubar_i = v_i + K Phi^i e0.
  Eigen::VectorXd linear = Eigen::VectorXd::Zero(horizon * (m + n));
  const Eigen::VectorXd x = state_.nominal + e0;
  double constant = x.dot(q * x);
  Eigen::VectorXd drift = e0;  // Phi^i e0
  Eigen::VectorXd lower(horizon * (m + n)), upper(horizon * (m + n));
  lower.setConstant(-kInfinity);
  upper.setConstant(kInfinity);
  for (int i = 0; i <= horizon; ++i) {
    if (i < horizon) {
      const Eigen::VectorXd feedback = gains_.K * drift;
      linear.segment(VIndex(i), m) = 2 * r * feedback;
      constant += feedback.dot(r * feedback);
      Eigen::VectorXd input_lower, input_upper;
      InputBoundsAt(ScenarioTime(i), &input_lower, &input_upper);
      if ((input_lower.array() > input_upper.array()).any()) {
        return Status::Invalid("input_bounds", "the input bounds are narrower than the tube's feedback K e at step " +
                                                    std::to_string(ScenarioTime(i)));
      }
      lower.segment(VIndex(i), m) = input_lower;
      upper.segment(VIndex(i), m) = input_upper;
    }
    if (i >= 1) {
      const Eigen::MatrixXd& weight = i < horizon ? q : gains_.P;
      linear.segment(ZIndex(i), n) = 2 * weight * drift;
      constant += drift.dot(weight * drift);
    }
    drift = phi * drift;
  }
  DRC_RETURN_IF_ERROR(nlp_->SetObjectiveLinear(linear, constant));
  DRC_RETURN_IF_ERROR(nlp_->SetVariableBounds(lower, upper));
  const Eigen::VectorXd start = spec_.system.A * state_.nominal;
  for (int row = 0; row < n; ++row) {
    DRC_RETURN_IF_ERROR(nlp_->SetPlainBounds(first_dynamics_index_ + row, start[row], start[row]));
  }
  if (!spec_.stationary || robust_stale_) {
    const int per_stage = static_cast<int>(spec_.constraints.size());
    ProgramConstraint constraint;
    for (int i = 1; i <= horizon; ++i) {
      StatusOr<const std::vector<std::shared_ptr<const RobustCounterpart>>*> built = CounterpartsAt(ScenarioTime(i));
      if (!built.ok()) return built.status();
      const auto& at_time = **built;
      constraint.variables = StageVariables(i);
      for (int c = 0; c < per_stage; ++c) {
        constraint.robust = at_time[static_cast<size_t>(c)];
        DRC_RETURN_IF_ERROR(
            nlp_->UpdateRobustConstraint(robust_indices_[static_cast<size_t>((i - 1) * per_stage + c)], constraint));
      }
    }
    robust_stale_ = false;
  }
  // A cold start rolls the nominal forward with v = 0.
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(horizon * (m + n));
  Eigen::VectorXd z = state_.nominal;
  for (int i = 1; i <= horizon; ++i) {
    z = spec_.system.A * z;
    initial.segment(ZIndex(i), n) = z;
  }
  return nlp_->SetInitialGuess(initial);
}

NlpWarmStart TubeController::ShiftedPlan(const NlpWarmStart& plan) const {
  const int n = num_states_, m = num_inputs_, horizon = spec_.horizon;
  NlpWarmStart shifted = plan;
  const Eigen::VectorXd& old = plan.w;
  for (int i = 0; i + 1 < horizon; ++i) shifted.w.segment(VIndex(i), m) = old.segment(VIndex(i + 1), m);
  for (int i = 1; i < horizon; ++i) shifted.w.segment(ZIndex(i), n) = old.segment(ZIndex(i + 1), n);
  const Eigen::VectorXd terminal = old.segment(ZIndex(horizon), n);
  shifted.w.segment(VIndex(horizon - 1), m) = gains_.K * terminal;
  shifted.w.segment(ZIndex(horizon), n) = (spec_.system.A + spec_.system.B * gains_.K) * terminal;
  // The bounds' multipliers follow their variables.
  for (Eigen::VectorXd* bound : {&shifted.bound_lower_multipliers, &shifted.bound_upper_multipliers}) {
    const Eigen::VectorXd before = *bound;
    for (int i = 0; i + 1 < horizon; ++i) bound->segment(VIndex(i), m) = before.segment(VIndex(i + 1), m);
    for (int i = 1; i < horizon; ++i) bound->segment(ZIndex(i), n) = before.segment(ZIndex(i + 1), n);
  }
  // Stage i's rows take stage i + 1's multipliers and auxiliaries.
  const int per_stage = static_cast<int>(spec_.constraints.size());
  auto take = [&](int to_index, int from_index) {
    const StatusOr<ScenarioNlp::ConstraintSpan> to = nlp_->SpanOf(to_index), from = nlp_->SpanOf(from_index);
    if (!to.ok() || !from.ok() || to->num_rows != from->num_rows || to->num_auxiliaries != from->num_auxiliaries) return;
    shifted.constraint_multipliers.segment(to->first_row, to->num_rows) =
        plan.constraint_multipliers.segment(from->first_row, from->num_rows);
    const Eigen::Index a = to->first_auxiliary, b = from->first_auxiliary, count = to->num_auxiliaries;
    shifted.w.segment(a, count) = plan.w.segment(b, count);
    shifted.bound_lower_multipliers.segment(a, count) = plan.bound_lower_multipliers.segment(b, count);
    shifted.bound_upper_multipliers.segment(a, count) = plan.bound_upper_multipliers.segment(b, count);
  };
  for (int i = 0; i + 1 < horizon; ++i) {
    for (int r = 0; r < n; ++r) take(first_dynamics_index_ + i * n + r, first_dynamics_index_ + (i + 1) * n + r);
  }
  for (int i = 1; i < horizon; ++i) {
    for (int c = 0; c < per_stage; ++c) {
      take(robust_indices_[static_cast<size_t>((i - 1) * per_stage + c)],
           robust_indices_[static_cast<size_t>(i * per_stage + c)]);
    }
  }
  // The last stage keeps its old auxiliaries at the new terminal state and,
  // with time-varying scenarios, under a new Kernel DRC basis, where they
  // can violate its rows by as much as the state's own margin; a start that
  // far off makes the QP start cold (twenty interior-point iterations
  // instead of five). The constant majorant at the new state is then the
  // better start.
  for (int c = 0; c < per_stage; ++c) {
    if (spec_.constraints[static_cast<size_t>(c)].method.kind != RobustMethodKind::kKernel) continue;
    const int index = robust_indices_[static_cast<size_t>((horizon - 1) * per_stage + c)];
    const StatusOr<double> kept = nlp_->RowViolation(index, shifted.w);
    if (!kept.ok() || *kept <= 0) continue;
    Eigen::VectorXd refit = shifted.w;
    if (!nlp_->FitConstantMajorant(index, &refit).ok()) continue;
    const StatusOr<double> fitted = nlp_->RowViolation(index, refit);
    if (fitted.ok() && *fitted < *kept) shifted.w = std::move(refit);
  }
  return shifted;
}

StatusOr<ControlStep> TubeController::Step(const Eigen::VectorXd& x) {
  const int n = num_states_, m = num_inputs_, horizon = spec_.horizon;
  if (x.size() != n) return Status::Invalid("x", "must have " + std::to_string(n) + " entries");
  if (!x.allFinite()) return Status::Invalid("x", "must be finite");
  const Eigen::VectorXd e0 = x - state_.nominal;
  // The window is the step's own until the step succeeds (an error leaves
  // the state as it was).
  ResidualWindow window = state_.window;
  AdaptationReport report;
  if (spec_.adaptation.active()) {
    window.Observe(x, spec_.system.A, spec_.system.B);
    StatusOr<TubeAdaptation::Decision> decision = adaptation_.Decide(state_.step, window);
    if (!decision.ok()) return decision.status();
    report = decision->report;
    ApplyAdaptation(std::move(*decision));
  }
  if (Status updated = UpdateParameters(e0); !updated.ok()) {
    if (!refreshed_) return updated;
    RevertRefresh();
    report.scenario_source = ScenarioSource::kModel;
    DRC_RETURN_IF_ERROR(UpdateParameters(e0));
  }

  NlpWarmStart warm;
  if (state_.has_plan) warm = ShiftedPlan(state_.plan);
  NlpSolution solution;
  DRC_RETURN_IF_ERROR(backend_.Solve(*nlp_, spec_.options, state_.has_plan ? &warm : nullptr, &solution));
  // Real-time iteration: a feasible iterate after the fixed iterations is
  // applied like an optimal one (see ControlStep::status).
  const bool real_time_answer = IsRealTimeAnswer(spec_.options, solution);

  ControlStep step;
  step.step = state_.step;
  step.status = solution.status;
  step.iterations = solution.iterations;
  step.solve_time_ms = solution.solve_time_ms;
  step.solver = solution.solver;
  step.kkt_residual = solution.kkt_residual;
  step.objective = solution.objective;
  step.nominal_state = state_.nominal;
  step.predicted_nominal.resize(horizon + 1, n);
  step.predicted_nominal.row(0) = state_.nominal.transpose();
  Eigen::VectorXd next_nominal;
  if (solution.status == SolveStatus::kOptimal || real_time_answer) {
    step.v = solution.w.segment(VIndex(0), m);
    for (int i = 1; i <= horizon; ++i) step.predicted_nominal.row(i) = solution.w.segment(ZIndex(i), n).transpose();
    next_nominal = solution.w.segment(ZIndex(1), n);
    state_.has_plan = true;
    state_.plan = solution.AsWarmStart();
  } else {
    step.fallback = true;
    Eigen::VectorXd lower, upper;
    InputBoundsAt(ScenarioTime(0), &lower, &upper);
    const Eigen::MatrixXd closed_loop = spec_.system.A + spec_.system.B * gains_.K;
    if (state_.has_plan) {
      // Walk the last optimal plan on, so that failures in a row keep
      // following it rather than coasting.
      state_.plan = ShiftedPlan(state_.plan);
      step.v = state_.plan.w.segment(VIndex(0), m);
    } else {
      step.v = gains_.K * state_.nominal;
    }
    step.v = step.v.cwiseMax(lower).cwiseMin(upper);
    next_nominal = spec_.system.A * state_.nominal + spec_.system.B * step.v;
    step.predicted_nominal.row(1) = next_nominal.transpose();
    for (int i = 2; i <= horizon; ++i) {
      step.predicted_nominal.row(i) =
          state_.has_plan ? Eigen::RowVectorXd(state_.plan.w.segment(ZIndex(i - 1), n).transpose())
                          : Eigen::RowVectorXd((closed_loop * step.predicted_nominal.row(i - 1).transpose()).transpose());
    }
  }
  step.u = gains_.K * e0 + step.v;
  if (spec_.adaptation.active()) {
    window.Remember(x, step.u);
    state_.window = std::move(window);
    step.adaptation = std::move(report);
  }
  state_.nominal = next_nominal;
  ++state_.step;
  return step;
}

Status TubeController::Reset(const Eigen::VectorXd& x0) {
  if (x0.size() != num_states_ || !x0.allFinite()) {
    return Status::Invalid("x0", "must be " + std::to_string(num_states_) + " finite numbers");
  }
  state_ = TubeControllerState{};
  state_.nominal = x0;
  if (spec_.adaptation.active()) {
    state_.window = ResidualWindow::Empty(spec_.adaptation.window, num_states_, num_inputs_);
  }
  return Status();
}

Status TubeController::RestoreState(TubeControllerState state) {
  if (state.nominal.size() != num_states_ || state.step < 0) {
    return Status::Invalid("state", "does not belong to this controller");
  }
  if (state.has_plan && state.plan.w.size() != nlp_->num_variables()) {
    return Status::Invalid("state.plan", "does not match this controller's program");
  }
  if (spec_.adaptation.active()) {
    const ResidualWindow& window = state.window;
    const bool fits = window.capacity == spec_.adaptation.window && window.inputs == num_inputs_ &&
                      window.residuals.cols() == num_states_ &&
                      window.residuals.rows() <= window.capacity &&
                      (!window.has_last ||
                       (window.last_state.size() == num_states_ && window.last_input.size() == num_inputs_));
    if (!fits) return Status::Invalid("state.window", "does not match this controller's adaptation");
  } else if (state.window.capacity != 0 || state.window.residuals.size() != 0) {
    return Status::Invalid("state.window", "this controller has no adaptation");
  }
  state_ = std::move(state);
  return Status();
}

void TubeController::ApplyAdaptation(TubeAdaptation::Decision decision) {
  for (size_t c = 0; c < spec_.constraints.size(); ++c) {
    if (spec_.constraints[c].method.kind != RobustMethodKind::kScenario) {
      spec_.constraints[c].method.epsilon = decision.report.radius[c];
    }
  }
  if (decision.scenarios.count() > 0) {
    scenarios_ = std::move(decision.scenarios);
    refreshed_ = true;
  } else if (refreshed_) {
    scenarios_ = offline_scenarios_;
    refreshed_ = false;
  }
  // Every adaptive step rebuilds its rows, even when nothing changed, so
  // that a controller restored from its window and one kept in memory run
  // exactly the same updates.
  counterparts_.clear();
  robust_stale_ = true;
}

void TubeController::RevertRefresh() {
  scenarios_ = offline_scenarios_;
  refreshed_ = false;
  counterparts_.clear();
  robust_stale_ = true;
}

}  // namespace drc
