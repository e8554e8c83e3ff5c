#include "operations/controller_operations.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <variant>

#include "api/controller_checks.h"
#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "operations/request_builder.h"
#include "operations/request_fields.h"
#include "solvers/mpc/dare.h"
#include "solvers/nlp/solve_status.h"

namespace drc::operations {
namespace {

using Clock = std::chrono::steady_clock;

bool SameBits(const std::vector<double>& left, const std::vector<double>& right) {
  return left.size() == right.size() &&
         (left.empty() || std::memcmp(left.data(), right.data(), left.size() * sizeof(double)) == 0);
}

bool SameBits(const ControllerStateSnapshot& left, const ControllerStateSnapshot& right) {
  return left.step == right.step && left.has_plan == right.has_plan && SameBits(left.nominal, right.nominal) &&
         SameBits(left.plan, right.plan) && SameBits(left.adaptation, right.adaptation);
}

// FNV-1a's 64-bit parameters.
constexpr std::uint64_t kDigestOffset = 14695981039346656037ull;
constexpr std::uint64_t kDigestPrime = 1099511628211ull;

void Mix(std::uint64_t word, std::uint64_t* digest) { *digest = (*digest ^ word) * kDigestPrime; }

void Mix(const std::vector<double>& values, std::uint64_t* digest) {
  Mix(values.size(), digest);
  for (double value : values) {
    std::uint64_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    Mix(bits, digest);
  }
}

void Append(const Eigen::VectorXd& vector, std::vector<double>* out) {
  out->insert(out->end(), vector.data(), vector.data() + vector.size());
}

// Seconds left until `deadline` (may be <= 0).
double SecondsLeft(Clock::time_point deadline) {
  return std::chrono::duration<double>(deadline - Clock::now()).count();
}

// The solve time a step may use when `left` seconds remain before its
// deadline: the answer still has to be encoded, sent to drcd and written
// durably before the deadline, so a tenth of what is left (at least 20 ms,
// at most 0.5 s) is kept for that. A solve that runs into this limit answers
// time_limit with the fallback input instead of the request answering 504.
double SolveTimeBefore(double left) { return left - std::clamp(0.1 * left, 0.02, 0.5); }

// The stored parts decode into a request and scenarios, or fail as the
// daemon's (not the user's) problem.
StatusOr<std::unique_ptr<TubeController>> RebuildFromStore(const StoredController& stored) {
  auto internal = [](const Status& status) {
    return Status(StatusCode::kInternal, "the stored controller does not rebuild: " + status.ToString());
  };
  StatusOr<nlohmann::json> parsed = drc::ParseJson(stored.spec_json);
  if (!parsed.ok()) return internal(parsed.status());
  StatusOr<api::ControllerCreateRequest> request = api::DecodeControllerCreateRequest(*parsed);
  if (!request.ok()) return internal(request.status());
  const int n = static_cast<int>(request->controller.system.A.size());
  StatusOr<ErrorScenarios> scenarios = UnflattenScenarios(stored.scenarios, n);
  if (!scenarios.ok()) return internal(scenarios.status());
  StatusOr<std::unique_ptr<TubeController>> controller = RebuildController(*request, std::move(*scenarios));
  if (!controller.ok()) return internal(controller.status());
  return controller;
}

}  // namespace

int ControllerScenarioSteps(int horizon) { return 2 * horizon; }

ScenarioMatrix FlattenScenarios(const ErrorScenarios& scenarios) {
  return ScenarioMatrix{scenarios.steps() + 1, scenarios.count() * scenarios.dimension(), scenarios.Flatten()};
}

StatusOr<ErrorScenarios> UnflattenScenarios(const ScenarioMatrix& matrix, int state_dimension) {
  if (state_dimension < 1 || matrix.rows < 1 || matrix.cols < state_dimension || matrix.cols % state_dimension != 0) {
    return Status::Invalid("/scenarios", "a " + std::to_string(matrix.rows) + " x " + std::to_string(matrix.cols) +
                                             " scenario matrix does not hold error vectors of " +
                                             std::to_string(state_dimension) + " states");
  }
  StatusOr<ErrorScenarios> scenarios =
      ErrorScenarios::Unflatten(matrix.cols / state_dimension, matrix.rows - 1, state_dimension, matrix.values);
  // Unflatten's "values" are the stored scenario matrix as a whole.
  if (!scenarios.ok()) return Status(scenarios.status().code(), scenarios.status().message(), "/scenarios");
  return scenarios;
}

ControllerStateSnapshot SnapshotState(const TubeControllerState& state) {
  ControllerStateSnapshot snapshot;
  snapshot.step = state.step;
  Append(state.nominal, &snapshot.nominal);
  snapshot.has_plan = state.has_plan;
  if (state.has_plan) {
    const NlpWarmStart& plan = state.plan;
    snapshot.plan.reserve(static_cast<size_t>(2 + 3 * plan.w.size() + plan.constraint_multipliers.size()));
    snapshot.plan.push_back(static_cast<double>(plan.w.size()));
    snapshot.plan.push_back(static_cast<double>(plan.constraint_multipliers.size()));
    Append(plan.w, &snapshot.plan);
    Append(plan.bound_lower_multipliers, &snapshot.plan);
    Append(plan.bound_upper_multipliers, &snapshot.plan);
    Append(plan.constraint_multipliers, &snapshot.plan);
  }
  if (state.window.capacity > 0) snapshot.adaptation = state.window.Flatten();
  return snapshot;
}

StatusOr<TubeControllerState> ParseSnapshot(const ControllerStateSnapshot& snapshot) {
  if (snapshot.step < 0 || snapshot.step > INT32_MAX) return Status::Invalid("/state/step", "is out of range");
  TubeControllerState state;
  state.step = static_cast<int>(snapshot.step);
  state.nominal = ToEigen(snapshot.nominal);
  state.has_plan = snapshot.has_plan;
  if (!snapshot.adaptation.empty()) {
    StatusOr<ResidualWindow> window =
        ResidualWindow::Unflatten(snapshot.adaptation, static_cast<int>(state.nominal.size()));
    if (!window.ok()) return Status::Invalid("/state/adaptation", window.status().message());
    state.window = std::move(*window);
  }
  if (!snapshot.has_plan) {
    if (!snapshot.plan.empty()) return Status::Invalid("/state/plan", "must be empty without a plan");
    return state;
  }
  const std::vector<double>& plan = snapshot.plan;
  auto is_size = [](double value) { return value >= 0 && value <= 1e9 && value == std::floor(value); };
  if (plan.size() < 2 || !is_size(plan[0]) || !is_size(plan[1])) {
    return Status::Invalid("/state/plan", "must start with the variable and constraint counts");
  }
  const auto variables = static_cast<Eigen::Index>(plan[0]), constraints = static_cast<Eigen::Index>(plan[1]);
  if (plan.size() != static_cast<size_t>(2 + 3 * variables + constraints)) {
    return Status::Invalid("/state/plan", "has " + std::to_string(plan.size()) + " numbers, not 2 + 3 * " +
                                              std::to_string(variables) + " + " + std::to_string(constraints));
  }
  const double* cursor = plan.data() + 2;
  auto take = [&cursor](Eigen::Index size) {
    Eigen::VectorXd part = Eigen::Map<const Eigen::VectorXd>(cursor, size);
    cursor += size;
    return part;
  };
  state.plan.w = take(variables);
  state.plan.bound_lower_multipliers = take(variables);
  state.plan.bound_upper_multipliers = take(variables);
  state.plan.constraint_multipliers = take(constraints);
  return state;
}

NoiseModel BuildNoiseModel(const api::NoiseSpec& noise) {
  if (const auto* gaussian = std::get_if<api::GaussianNoiseSpec>(&noise)) {
    return NoiseModel::Gaussian(ToEigen(gaussian->covariance));
  }
  return NoiseModel::Bootstrap(ToEigen(std::get<api::BootstrapNoiseSpec>(noise).samples));
}

StatusOr<TubeControllerSpec> BuildTubeControllerSpec(const api::ControllerBodySpec& body) {
  TubeControllerSpec spec;
  spec.system.A = ToEigen(body.system.A);
  spec.system.B = ToEigen(body.system.B);
  spec.cost.Q = ToEigen(body.cost.Q);
  spec.cost.R = ToEigen(body.cost.R);
  spec.horizon = body.horizon;
  const int n = static_cast<int>(spec.system.A.rows());
  for (size_t c = 0; c < body.constraints.size(); ++c) {
    const std::string pointer = "/constraints/" + std::to_string(c);
    StatusOr<std::shared_ptr<const UncertainConstraint>> constraint =
        BuildConstraint(body.constraints[c].constraint, n, n, pointer + "/constraint");
    if (!constraint.ok()) return constraint.status();
    StatusOr<RobustMethod> method = BuildMethod(body.constraints[c].method, pointer + "/method");
    if (!method.ok()) return method.status();
    spec.constraints.push_back(StateConstraint{std::move(*constraint), *method});
  }
  if (body.input_bounds) {
    spec.input_lower = ToEigen(body.input_bounds->lower);
    spec.input_upper = ToEigen(body.input_bounds->upper);
  }
  spec.stationary = body.stationary;
  spec.initial_state = ToEigen(body.initial_state);
  StatusOr<SolverOptions> options = BuildSolveOptions(body.options);
  if (!options.ok()) return options.status();
  spec.options = *options;
  if (body.adaptation) {
    const api::AdaptationSpec& adaptation = *body.adaptation;
    StatusOr<AdaptationMode> mode = ParseAdaptationMode(adaptation.mode);
    if (!mode.ok()) return Status::Invalid("/adaptation/mode", mode.status().message());
    StatusOr<RadiusConcentration> concentration = ParseRadiusConcentration(adaptation.radius.concentration);
    if (!concentration.ok()) {
      return Status::Invalid("/adaptation/radius/concentration", concentration.status().message());
    }
    spec.adaptation.mode = *mode;
    spec.adaptation.window = adaptation.window;
    spec.adaptation.radius.concentration = *concentration;
    spec.adaptation.radius.alpha = adaptation.radius.alpha;
    spec.adaptation.radius.resamples = adaptation.radius.resamples;
    spec.adaptation.radius.floor = adaptation.radius.floor;
    spec.adaptation.radius.ceiling = adaptation.radius.ceiling;
    spec.adaptation.radius.model_samples = adaptation.radius.model_samples;
    spec.adaptation.refresh.min_window = adaptation.refresh.min_window;
    spec.noise = BuildNoiseModel(body.noise);
    spec.adaptation_seed = body.seed;
  }
  return spec;
}

StatusOr<std::unique_ptr<TubeController>> RebuildController(const api::ControllerCreateRequest& request,
                                                            ErrorScenarios scenarios) {
  StatusOr<TubeControllerSpec> spec = BuildTubeControllerSpec(request.controller);
  if (!spec.ok()) return spec.status();
  StatusOr<std::unique_ptr<TubeController>> controller = TubeController::Create(std::move(*spec), std::move(scenarios));
  if (!controller.ok()) return InRequestTerms(controller.status());
  return controller;
}

StatusOr<BuiltController> BuildController(const api::ControllerCreateRequest& request) {
  const api::ControllerBodySpec& body = request.controller;
  StatusOr<TubeControllerSpec> spec = BuildTubeControllerSpec(body);
  if (!spec.ok()) return spec.status();
  const int n = static_cast<int>(spec->system.A.rows());

  StatusOr<ErrorScenarios> scenarios = Status();
  if (const auto* samples = std::get_if<api::ScenarioSamplesSpec>(&body.scenarios)) {
    const size_t columns = samples->error_samples.empty() ? 0 : samples->error_samples[0].size();
    if (columns != static_cast<size_t>(n)) {
      return Status::Invalid("/scenarios/error_samples/0", "has " + std::to_string(columns) +
                                                               " entries but the system has " + std::to_string(n) +
                                                               " states");
    }
    scenarios = ErrorScenarios::FromSamples(ToEigen(samples->error_samples));
  } else {
    // The DARE first: the scenarios run through its closed loop (and its
    // errors name /system, /cost before any sampling work).
    StatusOr<DareSolution> gains = SolveDare(spec->system, spec->cost);
    if (!gains.ok()) return gains.status();
    StatusOr<int> count = api::ScenarioCountFor(body.scenarios, n);
    if (!count.ok()) return count.status();
    const NoiseModel noise = BuildNoiseModel(body.noise);
    DRC_RETURN_IF_ERROR(noise.Validate(n));
    scenarios = ErrorScenarios::Sample(gains->closed_loop, noise,
                                       ErrorScenarioOptions{*count, ControllerScenarioSteps(body.horizon), body.seed});
  }
  if (!scenarios.ok()) return InRequestTerms(scenarios.status());

  BuiltController built;
  built.scenarios = FlattenScenarios(*scenarios);
  StatusOr<std::unique_ptr<TubeController>> controller = TubeController::Create(std::move(*spec), std::move(*scenarios));
  if (!controller.ok()) return InRequestTerms(controller.status());
  built.controller = std::move(*controller);
  built.view = DescribeController(*built.controller, "");
  built.state = SnapshotState(built.controller->state());
  return built;
}

api::ControllerView DescribeController(const TubeController& controller, const std::string& id) {
  api::ControllerView view;
  view.id = id;
  view.gain_K = FromEigen(controller.gains().K);
  view.terminal_P = FromEigen(controller.gains().P);
  view.scenario_count = controller.scenarios().count();
  view.state_dimension = static_cast<int>(controller.spec().system.A.rows());
  view.input_dimension = static_cast<int>(controller.spec().system.B.cols());
  view.horizon = controller.spec().horizon;
  view.step = controller.state().step;
  view.nominal_state = FromEigen(controller.state().nominal);
  return view;
}

api::StepResponse ToStepResponse(const ControlStep& step) {
  api::StepResponse response;
  response.step = step.step;
  response.u = FromEigen(step.u);
  response.v = FromEigen(step.v);
  response.nominal_state = FromEigen(step.nominal_state);
  response.predicted_nominal = FromEigen(step.predicted_nominal);
  response.status = SolveStatusName(step.status);
  response.fallback = step.fallback;
  response.solve_time_ms = step.solve_time_ms;
  response.iterations = step.iterations;
  response.objective = step.objective;
  response.solver = step.solver;
  response.kkt_residual = step.kkt_residual;
  if (step.adaptation.active) {
    api::AdaptationReportModel report;
    report.radius = step.adaptation.radius;
    report.shift = step.adaptation.shift;
    report.concentration = step.adaptation.concentration;
    report.scenario_source = ScenarioSourceName(step.adaptation.scenario_source);
    report.window = step.adaptation.window;
    response.adaptation = std::move(report);
  }
  return response;
}

// ---- the cache ---------------------------------------------------------------

std::uint64_t StateDigest(const ControllerStateSnapshot& state) {
  std::uint64_t digest = kDigestOffset;
  Mix(static_cast<std::uint64_t>(state.step), &digest);
  Mix(state.has_plan ? 1 : 0, &digest);
  Mix(state.nominal, &digest);
  Mix(state.plan, &digest);
  Mix(state.adaptation, &digest);
  return digest;
}

ControllerCache::ControllerCache(std::size_t capacity) : capacity_(std::max<std::size_t>(capacity, 1)) {}

ControllerCache::Entry* ControllerCache::Find(const std::string& controller_id, std::int64_t revision) {
  auto found = index_.find(controller_id);
  if (found == index_.end() || found->second->next_revision != revision) return nullptr;
  entries_.splice(entries_.begin(), entries_, found->second);
  return &entries_.front();
}

bool ControllerCache::Holds(const std::string& controller_id, std::int64_t revision, std::uint64_t digest) const {
  auto found = index_.find(controller_id);
  return found != index_.end() && found->second->next_revision == revision && found->second->digest == digest;
}

ControllerCache::Entry* ControllerCache::Insert(std::string controller_id, std::unique_ptr<TubeController> controller) {
  Forget(controller_id);
  const double own_time_limit_s = controller->spec().options.time_limit_s;
  entries_.push_front(Entry{controller_id, 0, std::nullopt, std::move(controller), own_time_limit_s});
  index_[controller_id] = entries_.begin();
  while (entries_.size() > capacity_) {
    index_.erase(entries_.back().id);
    entries_.pop_back();
  }
  return &entries_.front();
}

StatusOr<ControllerCache::Entry*> ControllerCache::Acquire(const std::string& controller_id, std::int64_t revision,
                                                           const StoredController* stored,
                                                           const ControllerStateSnapshot* state, bool* rebuilt,
                                                           bool* restored) {
  *rebuilt = false;
  *restored = false;
  if (state == nullptr) {
    // A reset replaces the whole state, so a cached controller serves it
    // at any revision.
    if (auto found = index_.find(controller_id); found != index_.end()) {
      found->second->next_revision = revision;
      return Find(controller_id, revision);
    }
  } else if (auto found = index_.find(controller_id); found != index_.end()) {
    Entry& entry = *found->second;
    if (entry.next_revision == revision && SameBits(SnapshotState(entry.controller->state()), *state)) {
      entry.digest = StateDigest(*state);
      return Find(controller_id, revision);
    }
    // Stale: another worker stepped it since. The stored state is all that
    // differs between this controller and a rebuilt one.
    StatusOr<TubeControllerState> parsed = ParseSnapshot(*state);
    if (parsed.ok() && entry.controller->RestoreState(std::move(*parsed)).ok()) {
      entry.next_revision = revision;
      entry.digest = StateDigest(*state);
      *restored = true;
      return Find(controller_id, revision);
    }
  }
  if (stored == nullptr) {
    return Status(StatusCode::kInternal, "controller " + controller_id + " at revision " + std::to_string(revision) +
                                             " is not cached and no stored spec was sent");
  }
  StatusOr<std::unique_ptr<TubeController>> controller = RebuildFromStore(*stored);
  if (!controller.ok()) return controller.status();
  if (state != nullptr) {
    StatusOr<TubeControllerState> restored = ParseSnapshot(*state);
    Status status = restored.ok() ? (*controller)->RestoreState(std::move(*restored)) : restored.status();
    if (!status.ok()) {
      return Status(StatusCode::kInternal,
                    "the stored state does not fit the controller: " + InRequestTerms(status).ToString());
    }
  }
  *rebuilt = true;
  Entry* entry = Insert(controller_id, std::move(*controller));
  if (state != nullptr) entry->digest = StateDigest(*state);
  return entry;
}

StatusOr<StepOutcome> ControllerCache::Step(const std::string& controller_id, std::int64_t revision,
                                            const StoredController* stored, const ControllerStateSnapshot* state,
                                            const Eigen::VectorXd& x, Deadline deadline) {
  StepOutcome outcome;
  StatusOr<Entry*> entry = Status(StatusCode::kInternal, "controller " + controller_id + " at revision " +
                                                             std::to_string(revision) + " was stepped without its state");
  if (state != nullptr) {
    entry = Acquire(controller_id, revision, stored, state, &outcome.rebuilt, &outcome.restored);
  } else if (Entry* held = Find(controller_id, revision); held != nullptr && held->digest.has_value()) {
    entry = held;
  }
  if (!entry.ok()) return entry.status();
  TubeController& controller = *(*entry)->controller;
  double time_limit = (*entry)->own_time_limit_s;
  if (deadline) {
    const double solve_time = SolveTimeBefore(SecondsLeft(*deadline));
    if (solve_time <= 0) return Status(StatusCode::kDeadlineExceeded, "the deadline passed before the step was solved");
    time_limit = std::min(time_limit, solve_time);
  }
  controller.SetTimeLimit(time_limit);
  StatusOr<ControlStep> step = controller.Step(x);
  if (!step.ok()) {
    // A rejected measurement leaves the controller as it was; its state is
    // still the stored one at `revision`.
    (*entry)->next_revision = revision;
    return InRequestTerms(step.status());
  }
  (*entry)->next_revision = revision + 1;
  outcome.response = ToStepResponse(*step);
  outcome.state = SnapshotState(controller.state());
  (*entry)->digest = StateDigest(outcome.state);
  return outcome;
}

StatusOr<ResetOutcome> ControllerCache::Reset(const std::string& controller_id, std::int64_t revision,
                                              const StoredController* stored, const Eigen::VectorXd& initial_state) {
  bool rebuilt = false;
  bool restored = false;
  StatusOr<Entry*> entry = Acquire(controller_id, revision, stored, nullptr, &rebuilt, &restored);
  if (!entry.ok()) return entry.status();
  TubeController& controller = *(*entry)->controller;
  Status status = controller.Reset(initial_state);
  if (!status.ok()) {
    // A freshly rebuilt controller is at step 0, not at the stored state. A
    // cached one keeps its state (the next step's state check restores the
    // stored one if it differs).
    if (rebuilt) Forget(controller_id);
    return InRequestTerms(status);
  }
  (*entry)->next_revision = revision + 1;
  ResetOutcome outcome{DescribeController(controller, controller_id), SnapshotState(controller.state())};
  (*entry)->digest = StateDigest(outcome.state);
  return outcome;
}

void ControllerCache::Forget(const std::string& controller_id) {
  auto found = index_.find(controller_id);
  if (found == index_.end()) return;
  entries_.erase(found->second);
  index_.erase(found);
}

// ---- experiments -------------------------------------------------------------

StatusOr<ClosedLoopSpec> BuildClosedLoopSpec(const api::ExperimentCreateRequest& request) {
  const api::ControllerBodySpec& body = request.controller;
  if (std::holds_alternative<api::ScenarioSamplesSpec>(body.scenarios)) {
    return Status::Invalid("/scenarios/error_samples", "only allowed for controllers; an experiment samples its scenarios per run");
  }
  StatusOr<TubeControllerSpec> controller = BuildTubeControllerSpec(body);
  if (!controller.ok()) return controller.status();
  const int n = static_cast<int>(controller->system.A.rows());
  StatusOr<int> count = api::ScenarioCountFor(body.scenarios, n);
  if (!count.ok()) return count.status();
  ClosedLoopSpec spec;
  spec.controller = std::move(*controller);
  spec.noise = BuildNoiseModel(body.noise);
  if (request.plant.noise) spec.plant_noise = BuildNoiseModel(*request.plant.noise);
  spec.plant_input = ToEigen(request.plant.B);
  spec.scenario_count = *count;
  spec.mismatch_lambda = request.plant.mismatch_lambda;
  spec.mismatch_pattern = ToEigen(request.plant.mismatch_pattern);
  spec.runs = request.runs;
  spec.steps = request.steps;
  spec.seed = body.seed;
  return spec;
}

int TrajectoryStride(int steps, int state_dimension, int input_dimension, int budget) {
  if (budget <= 0) return 1;
  const long long values = (static_cast<long long>(steps) + 1) * 2 * state_dimension +
                           static_cast<long long>(steps) * input_dimension;
  // Rows kept with stride s: ceil((T + 1) / s) of states, ceil(T / s) of
  // inputs, both at most ceil((T + 1) / s).
  const long long per_row = 2LL * state_dimension + input_dimension;
  if (values <= budget || per_row <= 0) return 1;
  const long long rows = std::max<long long>(1, budget / per_row);
  return static_cast<int>((static_cast<long long>(steps) + 1 + rows - 1) / rows);
}

namespace {

// Rows 0, stride, 2 stride, .. of `matrix`.
api::Matrix EveryStrideRow(const Eigen::MatrixXd& matrix, int stride) {
  api::Matrix rows;
  for (Eigen::Index row = 0; row < matrix.rows(); row += stride) {
    api::Vector& out = rows.emplace_back(static_cast<size_t>(matrix.cols()));
    for (Eigen::Index c = 0; c < matrix.cols(); ++c) out[static_cast<size_t>(c)] = matrix(row, c);
  }
  return rows;
}

}  // namespace

api::ClosedLoopRunModel ToRunModel(const ClosedLoopRun& run, int run_index, bool include_trajectories,
                                   int trajectory_values) {
  api::ClosedLoopRunModel model;
  model.run = run_index;
  model.satisfied.resize(static_cast<size_t>(run.satisfied.rows()));
  for (Eigen::Index k = 0; k < run.satisfied.rows(); ++k) {
    for (Eigen::Index c = 0; c < run.satisfied.cols(); ++c) model.satisfied[static_cast<size_t>(k)].push_back(run.satisfied(k, c));
  }
  model.cost = run.cost;
  model.failed_steps = run.failed_steps;
  model.solve_time_ms = run.solve_time_ms;
  for (const AdaptationStepSummary& step : run.adaptation) {
    model.radius.push_back(step.radius);
    model.refreshed.push_back(step.scenario_source == ScenarioSource::kModel ? 0 : 1);
  }
  if (include_trajectories) {
    const int stride = TrajectoryStride(static_cast<int>(run.inputs.rows()), static_cast<int>(run.states.cols()),
                                        static_cast<int>(run.inputs.cols()), trajectory_values);
    model.trajectory_stride = stride;
    model.states = EveryStrideRow(run.states, stride);
    model.nominal = EveryStrideRow(run.nominal, stride);
    model.inputs = EveryStrideRow(run.inputs, stride);
  }
  return model;
}

StatusOr<ExperimentChunk> RunExperimentChunk(const api::ExperimentCreateRequest& request, int first_run,
                                             int run_count, const ExperimentChunkOptions& options) {
  if (first_run < 0 || first_run >= request.runs) {
    return Status::Invalid("/first_run", "must be in [0, " + std::to_string(request.runs) + ")");
  }
  if (run_count < 1 || run_count > request.runs - first_run) {
    return Status::Invalid("/run_count", "must be in [1, " + std::to_string(request.runs - first_run) + "]");
  }
  StatusOr<ClosedLoopSpec> spec = BuildClosedLoopSpec(request);
  if (!spec.ok()) return spec.status();
  const double own_limit = spec->controller.options.time_limit_s;
  ExperimentChunk chunk;
  for (int run = first_run; run < first_run + run_count; ++run) {
    if (options.deadline) {
      const double left = SecondsLeft(*options.deadline);
      if (left <= 0) break;
      spec->controller.options.time_limit_s = std::min(own_limit, left);
    }
    StatusOr<ClosedLoopRun> result = SimulateClosedLoopRun(*spec, run);
    if (!result.ok()) return InRequestTerms(result.status());
    // A solve can only have hit the deadline-derived limit if the deadline
    // has passed by now; such a run is not the run without a deadline.
    if (options.deadline && SecondsLeft(*options.deadline) <= 0) break;
    chunk.runs.push_back(ToRunModel(*result, run, options.include_trajectories, options.trajectory_values));
  }
  chunk.complete = static_cast<int>(chunk.runs.size()) == run_count;
  if (chunk.runs.empty()) {
    return Status(StatusCode::kDeadlineExceeded, "the deadline passed before run " + std::to_string(first_run) +
                                                     " finished");
  }
  return chunk;
}

StatusOr<api::ClosedLoopResultModel> AggregateClosedLoopRuns(const std::vector<api::ClosedLoopRunModel>& runs) {
  std::vector<ClosedLoopRun> converted;
  converted.reserve(runs.size());
  for (size_t r = 0; r < runs.size(); ++r) {
    const api::ClosedLoopRunModel& model = runs[r];
    const std::string pointer = "/runs/" + std::to_string(r);
    const size_t steps = runs[0].satisfied.size();
    const size_t constraints = steps == 0 ? 0 : runs[0].satisfied[0].size();
    if (steps == 0) return Status::Invalid("/runs/0/satisfied", "must have one row per step");
    if (model.satisfied.size() != steps) {
      return Status::Invalid(pointer + "/satisfied", "has " + std::to_string(model.satisfied.size()) +
                                                         " steps but run 0 has " + std::to_string(steps));
    }
    ClosedLoopRun run;
    run.satisfied.resize(static_cast<Eigen::Index>(steps), static_cast<Eigen::Index>(constraints));
    for (size_t k = 0; k < steps; ++k) {
      if (model.satisfied[k].size() != constraints) {
        return Status::Invalid(pointer + "/satisfied/" + std::to_string(k),
                               "has " + std::to_string(model.satisfied[k].size()) + " entries but run 0 has " +
                                   std::to_string(constraints));
      }
      for (size_t c = 0; c < constraints; ++c) {
        run.satisfied(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(c)) = model.satisfied[k][c];
      }
    }
    run.cost = model.cost;
    run.failed_steps = model.failed_steps;
    run.solve_time_ms = model.solve_time_ms;
    if (model.radius.size() != model.refreshed.size() || (!model.radius.empty() && model.radius.size() != steps)) {
      return Status::Invalid(pointer + "/radius", "must have one entry per step, as many as refreshed");
    }
    for (size_t k = 0; k < model.radius.size(); ++k) {
      run.adaptation.push_back(AdaptationStepSummary{
          model.radius[k], model.refreshed[k] != 0 ? ScenarioSource::kResiduals : ScenarioSource::kModel});
    }
    converted.push_back(std::move(run));
  }
  const ClosedLoopResult result = AggregateClosedLoop(converted);
  api::ClosedLoopResultModel model;
  model.runs = result.runs;
  model.steps = result.steps;
  model.satisfaction = result.satisfaction;
  model.standard_error = result.standard_error;
  model.satisfaction_by_constraint = result.satisfaction_by_constraint;
  model.satisfaction_by_step = result.satisfaction_by_step;
  model.mean_cost = result.mean_cost;
  model.cost_standard_error = result.cost_standard_error;
  model.failed_steps = result.failed_steps;
  model.solve_time_p50_ms = result.solve_time_p50_ms;
  model.solve_time_p99_ms = result.solve_time_p99_ms;
  model.radius_by_step = result.radius_by_step;
  model.refreshed_by_step = result.refreshed_by_step;
  // The first runs (by index) that carry trajectories, at most the sample's.
  std::vector<const api::ClosedLoopRunModel*> sampled;
  for (const api::ClosedLoopRunModel& run : runs) {
    if (!run.states.empty() && run.run < api::kTrajectorySampleRuns) sampled.push_back(&run);
  }
  std::sort(sampled.begin(), sampled.end(), [](const auto* a, const auto* b) { return a->run < b->run; });
  if (!sampled.empty()) {
    api::TrajectorySampleModel sample;
    sample.stride = sampled.front()->trajectory_stride;
    for (const api::ClosedLoopRunModel* run : sampled) {
      // Every run of one experiment has the same shape, hence the same stride.
      if (run->trajectory_stride != sample.stride) {
        return Status::Invalid("/runs/" + std::to_string(run->run) + "/trajectory_stride",
                               "differs from the other sampled runs'");
      }
      sample.runs.push_back(run->run);
      sample.states.push_back(run->states);
      sample.nominal.push_back(run->nominal);
      sample.inputs.push_back(run->inputs);
    }
    model.trajectories = std::move(sample);
  }
  return model;
}

}  // namespace drc::operations
