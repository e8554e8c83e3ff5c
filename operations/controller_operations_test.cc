#include "operations/controller_operations.h"

#include <chrono>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "operations/request_builder.h"
#include "operations/worker_operations.h"
#include "solvers/constraints/expression_constraint.h"
#include "solvers/mpc/dare.h"
#include "solvers/mpc/tube_controller_test_support.h"

namespace drc::operations {
namespace {

constexpr const char* kExpConstraint = "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2";
constexpr const char* kLinConstraint = "abs(x2 + xi2) - 3";

api::Matrix SharedScenarios() {
  std::ifstream file(std::string(DRC_BENCH_DATA_DIR) + "/p-exp-scenarios.json");
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  StatusOr<nlohmann::json> parsed = drc::ParseJson(text);
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
  return parsed.ok() ? (*parsed)["scenarios"].get<api::Matrix>() : api::Matrix{};
}

api::MethodSpec Method(const char* name, double epsilon) {
  api::MethodSpec method;
  method.name = name;
  method.epsilon = epsilon;
  return method;
}

// The paper's double integrator (Nemmour, Schölkopf, Zhu, L4DC 2021) as a
// create request.
api::ControllerCreateRequest DoubleIntegrator(api::MethodSpec method) {
  api::ControllerCreateRequest request;
  api::ControllerBodySpec& body = request.controller;
  body.system = {{{1, 1}, {0, 1}}, {{0.5}, {1}}};
  body.cost = {{{1, 0}, {0, 1}}, {{1}}};
  body.horizon = 10;
  body.constraints.push_back({api::ExpressionSpec{kExpConstraint}, method});
  body.input_bounds = api::InputBoundsSpec{{-10}, {10}};
  body.noise = api::GaussianNoiseSpec{{{0.1, 0}, {0, 0.1}}};
  body.scenarios = api::ScenarioCountSpec{34};
  body.initial_state = {10, 0};
  body.seed = 7;
  body.options.tolerance = 1e-10;
  return request;
}

// The same controller built by hand (the tube controller tests' double
// integrator), with the request's input bounds |u| <= 10.
TubeControllerSpec DirectSpec(RobustMethod method) {
  TubeControllerSpec spec = testing_support::DoubleIntegrator(method);
  spec.input_lower = Eigen::VectorXd::Constant(1, -10);
  spec.input_upper = Eigen::VectorXd::Constant(1, 10);
  return spec;
}

void ExpectSameStep(const api::StepResponse& left, const api::StepResponse& right) {
  EXPECT_EQ(left.step, right.step);
  EXPECT_EQ(left.u, right.u);
  EXPECT_EQ(left.v, right.v);
  EXPECT_EQ(left.nominal_state, right.nominal_state);
  EXPECT_EQ(left.predicted_nominal, right.predicted_nominal);
  EXPECT_EQ(left.status, right.status);
  EXPECT_EQ(left.fallback, right.fallback);
  EXPECT_EQ(left.iterations, right.iterations);
  EXPECT_EQ(left.objective, right.objective);
  ASSERT_EQ(left.adaptation.has_value(), right.adaptation.has_value());
  if (left.adaptation) {
    EXPECT_EQ(left.adaptation->radius, right.adaptation->radius);
    EXPECT_EQ(left.adaptation->shift, right.adaptation->shift);
    EXPECT_EQ(left.adaptation->scenario_source, right.adaptation->scenario_source);
    EXPECT_EQ(left.adaptation->window, right.adaptation->window);
  }
}

void ExpectSameState(const ControllerStateSnapshot& left, const ControllerStateSnapshot& right) {
  EXPECT_EQ(left.step, right.step);
  EXPECT_EQ(left.nominal, right.nominal);
  EXPECT_EQ(left.has_plan, right.has_plan);
  EXPECT_EQ(left.plan, right.plan);
  EXPECT_EQ(left.adaptation, right.adaptation);
}

TEST(BuildController, StepEqualsTubeControllerUsedDirectly) {
  RobustMethod gradient;
  gradient.kind = RobustMethodKind::kGradient;
  gradient.epsilon = 0.1;
  StatusOr<BuiltController> built = BuildController(DoubleIntegrator(Method("gradient", 0.1)));
  ASSERT_TRUE(built.ok()) << built.status().ToString();

  // Direct: the DARE's closed loop, 34 trajectories for 2N steps, seed 7.
  const TubeControllerSpec spec = DirectSpec(gradient);
  StatusOr<DareSolution> gains = SolveDare(spec.system, spec.cost);
  ASSERT_TRUE(gains.ok());
  StatusOr<ErrorScenarios> scenarios = ErrorScenarios::Sample(
      gains->closed_loop, NoiseModel::Gaussian(0.1 * Eigen::Matrix2d::Identity()), ErrorScenarioOptions{34, 20, 7});
  ASSERT_TRUE(scenarios.ok());
  EXPECT_EQ(built->scenarios.values, scenarios->Flatten());
  EXPECT_EQ(built->scenarios.rows, 21);
  EXPECT_EQ(built->scenarios.cols, 68);
  StatusOr<std::unique_ptr<TubeController>> direct = TubeController::Create(spec, std::move(*scenarios));
  ASSERT_TRUE(direct.ok()) << direct.status().ToString();

  EXPECT_EQ(built->view.scenario_count, 34);
  EXPECT_EQ(built->view.gain_K, FromEigen(gains->K));
  EXPECT_EQ(built->view.terminal_P, FromEigen(gains->P));
  EXPECT_NEAR(built->view.terminal_P[0][1], 1.1180339887, 1e-9);
  EXPECT_EQ(built->view.step, 0);
  EXPECT_EQ(built->view.nominal_state, (api::Vector{10, 0}));
  EXPECT_FALSE(built->state.has_plan);

  for (const Eigen::Vector2d& x : {Eigen::Vector2d(10, 0), Eigen::Vector2d(9.1, -1.2)}) {
    StatusOr<ControlStep> ours = built->controller->Step(x);
    StatusOr<ControlStep> theirs = (*direct)->Step(x);
    ASSERT_TRUE(ours.ok() && theirs.ok());
    EXPECT_EQ(ours->status, SolveStatus::kOptimal);
    EXPECT_EQ(ours->u, theirs->u);
    EXPECT_EQ(ours->predicted_nominal, theirs->predicted_nominal);
    EXPECT_EQ(ours->solver, theirs->solver);
  }
}

TEST(BuildController, TheOptionsReachTheControllerAndTheReplyNamesTheBackend) {
  api::ControllerCreateRequest request = DoubleIntegrator(Method("gradient", 0.1));
  request.controller.options.solver = "ipopt";
  request.controller.options.real_time_iterations = 3;
  request.controller.options.max_iterations = 77;
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  const SolverOptions& options = built->controller->spec().options;
  EXPECT_EQ(options.solver, SolverChoice::kIpopt);
  EXPECT_EQ(options.real_time_iterations, 3);
  EXPECT_EQ(options.max_iterations, 77);
  StatusOr<ControlStep> step = built->controller->Step(Eigen::Vector2d(10, 0));
  ASSERT_TRUE(step.ok()) << step.status().ToString();
  EXPECT_EQ(step->solver, "ipopt");
  const api::StepResponse response = ToStepResponse(*step);
  EXPECT_EQ(response.solver, "ipopt");
  EXPECT_EQ(response.kkt_residual, step->kkt_residual);
  EXPECT_EQ(response.iterations, step->iterations);
  EXPECT_EQ(response.status, "optimal");
}

TEST(BuildController, ErrorSamplesAreUsedAsGiven) {
  api::ControllerCreateRequest request = DoubleIntegrator(Method("scenario", 0));
  const api::Matrix samples = SharedScenarios();
  ASSERT_EQ(samples.size(), 34u);
  request.controller.scenarios = api::ScenarioSamplesSpec{samples};
  request.controller.input_bounds.reset();
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  EXPECT_EQ(built->view.scenario_count, 34);
  EXPECT_EQ(built->scenarios.rows, 1);
  EXPECT_EQ(built->scenarios.cols, 68);
  std::vector<double> flat;
  for (const api::Vector& row : samples) flat.insert(flat.end(), row.begin(), row.end());
  EXPECT_EQ(built->scenarios.values, flat);
  // Stationary by construction (one stored step): step 0 is the benchmark
  // problem P-exp (bench/data/p-exp-scenarios.json) without its input bounds.
  StatusOr<ControlStep> step = built->controller->Step(Eigen::Vector2d(10, 0));
  ASSERT_TRUE(step.ok());
  ASSERT_EQ(step->status, SolveStatus::kOptimal);
  EXPECT_NEAR(step->objective, 276.558784802708, 1e-6);
}

TEST(BuildController, ScenarioCountFromLevelAndBeta) {
  api::ControllerCreateRequest request = DoubleIntegrator(Method("scenario", 0));
  request.controller.scenarios = api::ScenarioLevelSpec{0.85, 0.15, "simplified", 0};
  StatusOr<BuiltController> simplified = BuildController(request);
  ASSERT_TRUE(simplified.ok()) << simplified.status().ToString();
  EXPECT_EQ(simplified->view.scenario_count, 35);
  request.controller.scenarios = api::ScenarioLevelSpec{0.85, 0.15, "exact", 0};
  StatusOr<BuiltController> exact = BuildController(request);
  ASSERT_TRUE(exact.ok());
  EXPECT_EQ(exact->view.scenario_count, 22);
}

TEST(BuildController, BadInputsNameTheirFields) {
  struct Case {
    const char* name;
    void (*edit)(api::ControllerBodySpec*);
    const char* field;
  };
  const Case cases[] = {
      {"samples of the wrong width",
       [](api::ControllerBodySpec* body) { body->scenarios = api::ScenarioSamplesSpec{{{0.1, 0.2, 0.3}}}; },
       "/scenarios/error_samples/0"},
      {"Q of the wrong size", [](api::ControllerBodySpec* body) { body->cost.Q = {{1}}; }, "/cost/Q"},
      {"R not positive definite", [](api::ControllerBodySpec* body) { body->cost.R = {{-1}}; }, "/cost/R"},
      {"constraint over a third state",
       [](api::ControllerBodySpec* body) { body->constraints[0].constraint = api::ExpressionSpec{"x3 - 1"}; },
       "/constraints/0/constraint/expr"},
      {"rkhs_norm on an expression",
       [](api::ControllerBodySpec* body) { body->constraints[0].method = Method("rkhs_norm", 0.1); },
       "/constraints/0/method/name"},
      {"initial state of the wrong length", [](api::ControllerBodySpec* body) { body->initial_state = {1}; },
       "/initial_state"},
      {"covariance not PSD",
       [](api::ControllerBodySpec* body) { body->noise = api::GaussianNoiseSpec{{{0.1, 0}, {0, -0.1}}}; },
       "/noise/covariance"},
      {"bootstrap samples of the wrong width",
       [](api::ControllerBodySpec* body) { body->noise = api::BootstrapNoiseSpec{{{0.1}}}; }, "/noise/samples"},
      {"bounds of the wrong length",
       [](api::ControllerBodySpec* body) { body->input_bounds = api::InputBoundsSpec{{-1, -1}, {1, 1}}; },
       "/input_bounds/lower"},
      {"level too demanding",
       [](api::ControllerBodySpec* body) { body->scenarios = api::ScenarioLevelSpec{0.99999, 0.15, "simplified", 0}; },
       "/scenarios/level"},
      {"unstabilizable", [](api::ControllerBodySpec* body) { body->system.B = {{0}, {0}}; }, "/system"},
      {"unknown solver", [](api::ControllerBodySpec* body) { body->options.solver = "fast"; }, "/options/solver"},
      {"too many real-time iterations",
       [](api::ControllerBodySpec* body) { body->options.real_time_iterations = 101; }, "/options"},
  };
  for (const Case& bad : cases) {
    SCOPED_TRACE(bad.name);
    api::ControllerCreateRequest request = DoubleIntegrator(Method("scenario", 0));
    bad.edit(&request.controller);
    StatusOr<BuiltController> built = BuildController(request);
    ASSERT_FALSE(built.ok());
    EXPECT_EQ(built.status().code(), StatusCode::kInvalidArgument) << built.status().ToString();
    EXPECT_EQ(built.status().field(), bad.field) << built.status().ToString();
  }
}

// ---- persistence -------------------------------------------------------------

// What the daemon keeps of a controller, passed through JSON text as the
// worker protocol and the store would carry it.
struct Persisted {
  StoredController stored;
  ControllerStateSnapshot state;
  std::int64_t revision = 1;
};

Persisted Persist(const api::ControllerCreateRequest& request, const BuiltController& built) {
  Persisted persisted;
  persisted.stored.spec_json = api::Encode(request).dump();
  persisted.stored.scenarios = built.scenarios;
  persisted.state = built.state;
  return persisted;
}

// Through the bytes drcd and a worker exchange.
ControllerStateSnapshot ThroughMessage(const ControllerStateSnapshot& state) {
  WorkerMessage message;
  message.body["state"] = EncodeState(state, &message.numbers);
  StatusOr<WorkerMessage> parsed = DecodeWorkerMessage(EncodeWorkerMessage(message), JsonLimits{});
  EXPECT_TRUE(parsed.ok());
  StatusOr<ControllerStateSnapshot> decoded = DecodeState(parsed->body["state"], parsed->numbers);
  EXPECT_TRUE(decoded.ok()) << decoded.status().ToString();
  return *decoded;
}

TEST(Snapshot, RoundTripsBitExactly) {
  TubeControllerState state;
  state.step = 3;
  state.nominal = Eigen::Vector2d(0.1, -1.0 / 3);
  state.has_plan = true;
  state.plan.w = Eigen::Vector3d(1e-300, -0.0, 2.0 / 3);
  state.plan.bound_lower_multipliers = Eigen::Vector3d(1, 2, 3);
  state.plan.bound_upper_multipliers = Eigen::Vector3d(4, 5, 6);
  state.plan.constraint_multipliers = Eigen::Vector2d(7, 8);
  const ControllerStateSnapshot snapshot = ThroughMessage(SnapshotState(state));
  EXPECT_EQ(snapshot.plan.size(), 2u + 9 + 2);
  EXPECT_EQ(snapshot.plan[0], 3);
  EXPECT_EQ(snapshot.plan[1], 2);
  StatusOr<TubeControllerState> parsed = ParseSnapshot(snapshot);
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(parsed->nominal, state.nominal);
  EXPECT_EQ(parsed->plan.w, state.plan.w);
  EXPECT_TRUE(std::signbit(parsed->plan.w[1]));
  EXPECT_EQ(parsed->plan.constraint_multipliers, state.plan.constraint_multipliers);

  ControllerStateSnapshot short_plan = snapshot;
  short_plan.plan.pop_back();
  EXPECT_EQ(ParseSnapshot(short_plan).status().field(), "/state/plan");
}

class ControllerCacheRebuild : public ::testing::TestWithParam<const char*> {};

TEST_P(ControllerCacheRebuild, RebuiltFromPersistedStateStepsBitIdentically) {
  // Time-varying gradient tightening with input bounds: every part of the
  // state (step, nominal, plan with multipliers, and with adaptation the
  // residual window that decides the next radius and scenarios) matters.
  api::ControllerCreateRequest request = DoubleIntegrator(Method("gradient", 0.1));
  const bool adaptive = std::string(GetParam()) != "off";
  if (adaptive) request.controller.adaptation = api::AdaptationSpec{GetParam(), 50, {}, {2}};
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  Persisted persisted = Persist(request, *built);

  ControllerCache cached;  // keeps the controller between steps
  const std::vector<Eigen::Vector2d> measurements = {{10, 0}, {9.3, -1.4}, {7.2, -2.1}};
  for (const Eigen::Vector2d& x : measurements) {
    SCOPED_TRACE(persisted.state.step);
    ControllerCache fresh;  // a restarted worker: nothing cached
    StatusOr<StepOutcome> rebuilt =
        fresh.Step("c-1", persisted.revision, &persisted.stored, &persisted.state, x);
    StatusOr<StepOutcome> kept = cached.Step("c-1", persisted.revision, &persisted.stored, &persisted.state, x);
    ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
    ASSERT_TRUE(kept.ok()) << kept.status().ToString();
    EXPECT_TRUE(rebuilt->rebuilt);
    EXPECT_EQ(kept->rebuilt, persisted.state.step == 0);  // only the first step builds
    EXPECT_EQ(kept->response.status, "optimal");
    ExpectSameStep(kept->response, rebuilt->response);
    ExpectSameState(kept->state, rebuilt->state);
    ASSERT_EQ(kept->response.adaptation.has_value(), adaptive);
    // Step k's window holds the residuals r(0..k-1) of the steps before it.
    if (adaptive) {
      EXPECT_EQ(kept->response.adaptation->window, persisted.state.step);
    }
    EXPECT_EQ(kept->state.adaptation.empty(), !adaptive);
    // The daemon stores the new state (through JSON) as revision + 1.
    persisted.state = ThroughMessage(kept->state);
    ++persisted.revision;
    EXPECT_TRUE(cached.Contains("c-1"));
  }
  EXPECT_EQ(persisted.state.step, 3);
  EXPECT_TRUE(persisted.state.has_plan);
}

INSTANTIATE_TEST_SUITE_P(Adaptation, ControllerCacheRebuild, ::testing::Values("off", "radius_and_refresh"));

TEST(ControllerCache, AStaleControllerTakesTheStoredStateAndStepsAsTheOtherWorkerWould) {
  // Two workers' caches: steps alternate between them (the pool sends a
  // step to the other worker when the usual one is busy). Each step from a
  // stale entry must equal, bit for bit, the step of a cache that has just
  // served the previous one.
  const api::ControllerCreateRequest request = DoubleIntegrator(Method("gradient", 0.1));
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok());
  Persisted persisted = Persist(request, *built);
  ControllerCache first_worker, second_worker, reference;
  EXPECT_FALSE(first_worker.Contains("c-1"));
  const std::vector<Eigen::Vector2d> measurements = {{10, 0}, {9.3, -1.4}, {7.2, -2.1}, {5.5, -2.4}};
  for (size_t k = 0; k < measurements.size(); ++k) {
    SCOPED_TRACE(k);
    ControllerCache& worker = k % 2 == 0 ? first_worker : second_worker;
    const bool cached = worker.Contains("c-1");
    EXPECT_EQ(cached, k >= 2) << "each worker builds once, then only takes states";
    StatusOr<StepOutcome> step = worker.Step("c-1", persisted.revision, cached ? nullptr : &persisted.stored,
                                             &persisted.state, measurements[k]);
    StatusOr<StepOutcome> expected =
        reference.Step("c-1", persisted.revision, &persisted.stored, &persisted.state, measurements[k]);
    ASSERT_TRUE(step.ok()) << step.status().ToString();
    ASSERT_TRUE(expected.ok());
    EXPECT_EQ(step->rebuilt, k < 2);
    EXPECT_EQ(step->restored, k >= 2);
    ExpectSameStep(step->response, expected->response);
    ExpectSameState(step->state, expected->state);
    persisted.state = ThroughMessage(step->state);
    ++persisted.revision;
  }
  // A bad measurement is the user's, names /x, and leaves the entry usable.
  StatusOr<StepOutcome> bad = first_worker.Step("c-1", persisted.revision, nullptr, &persisted.state, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(bad.status().field(), "/x");
  EXPECT_TRUE(first_worker.Contains("c-1"));
  // Not cached and nothing to rebuild from is the daemon's bug.
  ControllerCache empty;
  EXPECT_EQ(empty.Step("c-1", 1, nullptr, &persisted.state, Eigen::Vector2d(10, 0)).status().code(),
            StatusCode::kInternal);
}

TEST(ControllerCache, AHeldStateStepsWithoutBeingSentAndOnlyTheStateItProduced) {
  const api::ControllerCreateRequest request = DoubleIntegrator(Method("gradient", 0.1));
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok());
  Persisted persisted = Persist(request, *built);
  ControllerCache cache, reference;
  StatusOr<StepOutcome> first = cache.Step("c-1", 1, &persisted.stored, &persisted.state, Eigen::Vector2d(10, 0));
  ASSERT_TRUE(first.ok());
  const std::uint64_t digest = StateDigest(first->state);
  EXPECT_TRUE(cache.Holds("c-1", 2, digest));
  EXPECT_FALSE(cache.Holds("c-1", 1, digest)) << "another revision";
  EXPECT_FALSE(cache.Holds("c-2", 2, digest)) << "another controller";
  EXPECT_FALSE(cache.Holds("c-1", 2, digest ^ 1)) << "another state stored at that revision";
  // Held: the step without the state equals the one given it, bit for bit.
  StatusOr<StepOutcome> held = cache.Step("c-1", 2, nullptr, nullptr, Eigen::Vector2d(9, -1));
  StatusOr<StepOutcome> given =
      reference.Step("c-1", 2, &persisted.stored, &first->state, Eigen::Vector2d(9, -1));
  ASSERT_TRUE(held.ok()) << held.status().ToString();
  ASSERT_TRUE(given.ok());
  EXPECT_FALSE(held->rebuilt);
  EXPECT_FALSE(held->restored);
  ExpectSameStep(held->response, given->response);
  ExpectSameState(held->state, given->state);
  EXPECT_TRUE(cache.Holds("c-1", 3, StateDigest(held->state)));
  // A rejected measurement keeps the held state at its revision.
  EXPECT_EQ(cache.Step("c-1", 3, nullptr, nullptr, Eigen::Vector3d(1, 2, 3)).status().field(), "/x");
  EXPECT_TRUE(cache.Holds("c-1", 3, StateDigest(held->state)));
  // Without a held state, a step without its state is the daemon's bug.
  EXPECT_EQ(cache.Step("c-1", 4, nullptr, nullptr, Eigen::Vector2d(8, -1)).status().code(), StatusCode::kInternal);
  // The digest sees every bit: -0 is not +0.
  ControllerStateSnapshot zero = held->state, negative_zero = held->state;
  zero.plan.back() = 0.0;
  negative_zero.plan.back() = -0.0;
  EXPECT_NE(StateDigest(zero), StateDigest(negative_zero));
  // A reset's state is held too.
  StatusOr<ResetOutcome> reset = cache.Reset("c-1", 3, nullptr, Eigen::Vector2d(10, 0));
  ASSERT_TRUE(reset.ok());
  EXPECT_TRUE(cache.Holds("c-1", 4, StateDigest(reset->state)));
}

TEST(ControllerCache, ResetStartsAgainWithTheSameScenarios) {
  const api::ControllerCreateRequest request = DoubleIntegrator(Method("gradient", 0.1));
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok());
  Persisted persisted = Persist(request, *built);
  ControllerCache cache;
  StatusOr<StepOutcome> first = cache.Step("c-1", 1, &persisted.stored, &persisted.state, Eigen::Vector2d(10, 0));
  ASSERT_TRUE(first.ok());
  StatusOr<StepOutcome> second = cache.Step("c-1", 2, nullptr, &first->state, Eigen::Vector2d(9, -1));
  ASSERT_TRUE(second.ok());

  StatusOr<ResetOutcome> reset = cache.Reset("c-1", 3, nullptr, Eigen::Vector2d(10, 0));
  ASSERT_TRUE(reset.ok()) << reset.status().ToString();
  EXPECT_EQ(reset->controller.id, "c-1");
  EXPECT_EQ(reset->controller.step, 0);
  EXPECT_EQ(reset->controller.scenario_count, 34);
  ExpectSameState(reset->state, built->state);
  // After the reset the first step comes again, bit for bit.
  StatusOr<StepOutcome> again = cache.Step("c-1", 4, nullptr, &reset->state, Eigen::Vector2d(10, 0));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_FALSE(again->rebuilt);
  ExpectSameStep(again->response, first->response);
  ExpectSameState(again->state, first->state);

  EXPECT_EQ(cache.Reset("c-1", 5, nullptr, Eigen::Vector3d(1, 2, 3)).status().field(), "/initial_state");
}

TEST(ControllerCache, KeepsAtMostItsCapacityLeastRecentlyUsedOut) {
  const api::ControllerCreateRequest request = DoubleIntegrator(Method("scenario", 0));
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok());
  const Persisted persisted = Persist(request, *built);
  ControllerCache cache(2);
  for (const char* id : {"a", "b"}) {
    ASSERT_TRUE(cache.Reset(id, 1, &persisted.stored, Eigen::Vector2d(10, 0)).ok());
  }
  ASSERT_TRUE(cache.Reset("a", 2, nullptr, Eigen::Vector2d(10, 0)).ok());  // a is now the most recent
  ASSERT_TRUE(cache.Reset("c", 1, &persisted.stored, Eigen::Vector2d(10, 0)).ok());
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_TRUE(cache.Contains("a"));
  EXPECT_FALSE(cache.Contains("b"));
  EXPECT_TRUE(cache.Contains("c"));
  cache.Forget("a");
  EXPECT_FALSE(cache.Contains("a"));
  EXPECT_EQ(cache.size(), 1u);
}

TEST(ControllerCache, DeadlineStopsTheSolve) {
  // Kernel DRC: its cold solve takes about 200 ms on the SQP, far beyond the
  // 5 ms left below (the gradient method's 4 ms no longer were).
  const api::ControllerCreateRequest request = DoubleIntegrator(Method("kernel", 0.1));
  StatusOr<BuiltController> built = BuildController(request);
  ASSERT_TRUE(built.ok());
  const Persisted persisted = Persist(request, *built);
  ControllerCache cache;
  ASSERT_TRUE(cache.Reset("c-1", 1, &persisted.stored, Eigen::Vector2d(10, 0)).ok());  // build outside the deadline
  // 300 us leave no solve time once the answer's reserve (at least 20 ms)
  // is kept; 25 ms leave about 5 ms, less than the cold solve needs.
  const auto too_close = std::chrono::steady_clock::now() + std::chrono::microseconds(300);
  EXPECT_EQ(cache.Step("c-1", 2, nullptr, &persisted.state, Eigen::Vector2d(10, 0), too_close).status().code(),
            StatusCode::kDeadlineExceeded);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(25);
  StatusOr<StepOutcome> step = cache.Step("c-1", 2, nullptr, &persisted.state, Eigen::Vector2d(10, 0), deadline);
  ASSERT_TRUE(step.ok()) << step.status().ToString();
  EXPECT_EQ(step->response.status, "time_limit");
  EXPECT_TRUE(step->response.fallback);
  EXPECT_EQ(step->state.step, 1);

  const auto passed = std::chrono::steady_clock::now() - std::chrono::milliseconds(1);
  EXPECT_EQ(cache.Step("c-1", 3, nullptr, &step->state, Eigen::Vector2d(10, 0), passed).status().code(),
            StatusCode::kDeadlineExceeded);
  // Without a deadline the controller's own limit applies again.
  StatusOr<StepOutcome> unlimited = cache.Step("c-1", 3, nullptr, &step->state, Eigen::Vector2d(10, 0));
  ASSERT_TRUE(unlimited.ok());
  EXPECT_EQ(unlimited->response.status, "optimal");
}

// ---- experiments -------------------------------------------------------------

api::ExperimentCreateRequest PaperExperiment(int runs, int steps) {
  api::ExperimentCreateRequest request;
  request.controller = DoubleIntegrator(Method("scenario", 0)).controller;
  request.controller.constraints.insert(request.controller.constraints.begin(),
                                        {api::ExpressionSpec{kLinConstraint}, Method("scenario", 0)});
  request.controller.seed = 3;
  request.plant.mismatch_lambda = 0.1;
  request.runs = runs;
  request.steps = steps;
  return request;
}

TEST(RunExperimentChunk, EqualsSimulateClosedLoopRunDirectly) {
  const api::ExperimentCreateRequest request = PaperExperiment(3, 4);
  StatusOr<ExperimentChunk> chunk = RunExperimentChunk(request, 1, 2, ExperimentChunkOptions{true, 0, {}});
  ASSERT_TRUE(chunk.ok()) << chunk.status().ToString();
  ASSERT_EQ(chunk->runs.size(), 2u);
  EXPECT_TRUE(chunk->complete);

  ClosedLoopSpec spec;
  spec.controller = DirectSpec(RobustMethod{});
  auto lin = ExpressionConstraint::Create(kLinConstraint, 2, 2);
  ASSERT_TRUE(lin.ok());
  spec.controller.constraints.insert(spec.controller.constraints.begin(), {std::move(*lin), RobustMethod{}});
  spec.noise = NoiseModel::Gaussian(0.1 * Eigen::Matrix2d::Identity());
  spec.scenario_count = 34;
  spec.mismatch_lambda = 0.1;
  spec.runs = 3;
  spec.steps = 4;
  spec.seed = 3;
  std::vector<ClosedLoopRun> direct;
  for (int run = 1; run <= 2; ++run) {
    StatusOr<ClosedLoopRun> result = SimulateClosedLoopRun(spec, run);
    ASSERT_TRUE(result.ok()) << result.status().ToString();
    const api::ClosedLoopRunModel& ours = chunk->runs[static_cast<size_t>(run - 1)];
    EXPECT_EQ(ours.run, run);
    const api::ClosedLoopRunModel theirs = ToRunModel(*result, run, true);
    EXPECT_EQ(ours.satisfied, theirs.satisfied);
    EXPECT_EQ(ours.cost, theirs.cost);
    EXPECT_EQ(ours.failed_steps, theirs.failed_steps);
    EXPECT_EQ(ours.states, theirs.states);
    EXPECT_EQ(ours.inputs, theirs.inputs);
    EXPECT_EQ(ours.solve_time_ms.size(), 4u);
    direct.push_back(std::move(*result));
  }

  // Through the run JSON and back, the aggregate is AggregateClosedLoop's.
  std::vector<api::ClosedLoopRunModel> decoded;
  for (const api::ClosedLoopRunModel& run : chunk->runs) {
    StatusOr<nlohmann::json> parsed = drc::ParseJson(api::Encode(run).dump());
    ASSERT_TRUE(parsed.ok());
    StatusOr<api::ClosedLoopRunModel> back = api::DecodeClosedLoopRun(*parsed);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    decoded.push_back(*back);
  }
  StatusOr<api::ClosedLoopResultModel> result = AggregateClosedLoopRuns(decoded);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const ClosedLoopResult expected = AggregateClosedLoop(direct);
  EXPECT_EQ(result->runs, 2);
  EXPECT_EQ(result->steps, 4);
  EXPECT_EQ(result->satisfaction, expected.satisfaction);
  EXPECT_EQ(result->satisfaction_by_constraint, expected.satisfaction_by_constraint);
  EXPECT_EQ(result->satisfaction_by_step, expected.satisfaction_by_step);
  EXPECT_EQ(result->mean_cost, expected.mean_cost);
  EXPECT_EQ(result->failed_steps, expected.failed_steps);
  // Both runs carry trajectories, and both are among the first five: the
  // sample holds them in run order, every step.
  ASSERT_TRUE(result->trajectories.has_value());
  EXPECT_EQ(result->trajectories->runs, (std::vector<int>{1, 2}));
  EXPECT_EQ(result->trajectories->stride, 1);
  ASSERT_EQ(result->trajectories->states.size(), 2u);
  EXPECT_EQ(result->trajectories->states[1], ToRunModel(direct[1], 2, true).states);
  EXPECT_EQ(result->trajectories->inputs[0], ToRunModel(direct[0], 1, true).inputs);
}

TEST(RunExperimentChunk, TrajectoriesAreThinnedToTheirBudget) {
  // T = 99, n = 2, m = 1: 100 rows of 2 + 2 and 99 of 1 are 499 numbers.
  // 100 allowed: 20 rows of 5, stride ceil(100 / 20) = 5, which keeps
  // k = 0, 5, .., 95: 20 rows of states and nominal (80) and 20 of inputs.
  EXPECT_EQ(TrajectoryStride(99, 2, 1, 100), 5);
  EXPECT_EQ(TrajectoryStride(99, 2, 1, 499), 1);
  EXPECT_EQ(TrajectoryStride(99, 2, 1, 0), 1);
  EXPECT_EQ(TrajectoryStride(99, 2, 1, 3), 100);  // not even a row fits: the first row alone

  const api::ExperimentCreateRequest request = PaperExperiment(1, 12);
  StatusOr<ExperimentChunk> full = RunExperimentChunk(request, 0, 1, ExperimentChunkOptions{true, 0, {}});
  // 13 rows of 4 and 12 of 1 are 64 numbers; 30 allowed: 6 rows of 5, stride 3.
  StatusOr<ExperimentChunk> thinned = RunExperimentChunk(request, 0, 1, ExperimentChunkOptions{true, 30, {}});
  ASSERT_TRUE(full.ok() && thinned.ok());
  const api::ClosedLoopRunModel& all = full->runs[0];
  const api::ClosedLoopRunModel& some = thinned->runs[0];
  EXPECT_EQ(some.trajectory_stride, 3);
  ASSERT_EQ(all.states.size(), 13u);
  ASSERT_EQ(some.states.size(), 5u);  // k = 0, 3, 6, 9, 12
  ASSERT_EQ(some.inputs.size(), 4u);  // k = 0, 3, 6, 9
  for (size_t row = 0; row < some.states.size(); ++row) {
    EXPECT_EQ(some.states[row], all.states[3 * row]);
    EXPECT_EQ(some.nominal[row], all.nominal[3 * row]);
  }
  for (size_t row = 0; row < some.inputs.size(); ++row) EXPECT_EQ(some.inputs[row], all.inputs[3 * row]);
  EXPECT_LE(2 * some.states.size() * 2 + some.inputs.size(), 30u);
  // The aggregate carries the run's stride.
  StatusOr<api::ClosedLoopResultModel> result = AggregateClosedLoopRuns(thinned->runs);
  ASSERT_TRUE(result.ok());
  ASSERT_TRUE(result->trajectories.has_value());
  EXPECT_EQ(result->trajectories->stride, 3);
  EXPECT_EQ(result->trajectories->runs, (std::vector<int>{0}));
}

TEST(RunExperimentChunk, RangeAndRunShapesAreChecked) {
  const api::ExperimentCreateRequest request = PaperExperiment(2, 2);
  EXPECT_EQ(RunExperimentChunk(request, 2, 1).status().field(), "/first_run");
  EXPECT_EQ(RunExperimentChunk(request, 1, 2).status().field(), "/run_count");
  api::ExperimentCreateRequest bad_plant = request;
  bad_plant.plant.B = {{1, 2}, {3, 4}};
  EXPECT_EQ(RunExperimentChunk(bad_plant, 0, 1).status().field(), "/plant/B");

  api::ClosedLoopRunModel one{0, {{true}, {false}}, 1, 0, {1, 1}, {}, {}, {}, {}, {}, 1};
  api::ClosedLoopRunModel other{1, {{true}}, 1, 0, {1}, {}, {}, {}, {}, {}, 1};
  EXPECT_EQ(AggregateClosedLoopRuns({one, other}).status().field(), "/runs/1/satisfied");
  other.satisfied = {{true, true}, {true, true}};
  EXPECT_EQ(AggregateClosedLoopRuns({one, other}).status().field(), "/runs/1/satisfied/0");
  other.satisfied = {{true}, {true}};
  other.solve_time_ms = {1, 1};
  other.radius = {0.5};
  other.refreshed = {0};
  EXPECT_EQ(AggregateClosedLoopRuns({one, other}).status().field(), "/runs/1/radius") << "one radius per step";
}

TEST(RunExperimentChunk, DeadlineKeepsOnlyWholeRuns) {
  const api::ExperimentCreateRequest request = PaperExperiment(2, 2);
  ExperimentChunkOptions passed;
  passed.deadline = std::chrono::steady_clock::now();
  EXPECT_EQ(RunExperimentChunk(request, 0, 2, passed).status().code(), StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace drc::operations
