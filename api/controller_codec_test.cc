#include "api/controller_codec.h"

#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/codec_test_support.h"
#include "api/json_codec.h"

namespace drc::api {
namespace {

using nlohmann::json;
using namespace api::testing;  // Parse, ExpectRoundTrip, the BadInput table

// The contract's example ControllerCreatePExp (api/openapi.yaml).
constexpr const char* kControllerPExp = R"({
  "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
  "cost": {"Q": [[1, 0], [0, 1]], "R": [[1]]},
  "horizon": 10,
  "constraints": [{"constraint": {"type": "expression", "expr": "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"},
                   "method": {"name": "kernel", "epsilon": 0.1}}],
  "input_bounds": {"lower": [-10], "upper": [10]},
  "noise": {"covariance": [[0.1, 0], [0, 0.1]]},
  "scenarios": {"count": 34},
  "initial_state": [10, 0],
  "seed": 1})";

// The contract's example ExperimentCreateKernel.
constexpr const char* kExperimentKernel = R"({
  "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
  "cost": {"Q": [[1, 0], [0, 1]], "R": [[1]]},
  "horizon": 10,
  "constraints": [{"constraint": {"type": "expression", "expr": "abs(x2 + xi2) - 3"},
                   "method": {"name": "kernel", "epsilon": 0.1}},
                  {"constraint": {"type": "expression", "expr": "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"},
                   "method": {"name": "kernel", "epsilon": 0.1}}],
  "input_bounds": {"lower": [-10], "upper": [10]},
  "noise": {"covariance": [[0.1, 0], [0, 0.1]]},
  "scenarios": {"level": 0.85, "beta": 0.15},
  "initial_state": [10, 0],
  "seed": 1,
  "plant": {"mismatch_lambda": 0.1},
  "runs": 5,
  "steps": 20})";

constexpr const char* kStepResponse = R"({"step": 0, "u": [-3.4], "v": [-3.4], "nominal_state": [10, 0],
  "predicted_nominal": [[10, 0], [8.3, -3.4]], "status": "optimal", "fallback": false, "solve_time_ms": 15.2,
  "iterations": 14, "objective": 276.558784802708, "solver": "sqp", "kkt_residual": 2.5e-9})";

constexpr const char* kExperimentDone = R"({"id": "e-0a9b11", "status": "done", "progress": 1, "runs": 2,
  "runs_done": 2, "steps": 5, "result": {"runs": 2, "steps": 5, "satisfaction": 0.5,
  "standard_error": 0.09999999999999998, "satisfaction_by_constraint": [0.9, 0.6],
  "satisfaction_by_step": [1, 0.5, 0.5, 0, 0.5], "mean_cost": 393.56367677393746,
  "cost_standard_error": 2.4917586410377908, "failed_steps": 0, "solve_time_p50_ms": 436.609696,
  "solve_time_p99_ms": 1434.125691}})";

constexpr const char* kControllerView = R"({"id": "c-7f3a9e",
  "gain_K": [[-0.43448324327595583, -1.0284659329503845]],
  "terminal_P": [[2.3671014909478774, 1.1180339887498945], [1.1180339887498945, 2.5874829273253335]],
  "scenario_count": 34, "state_dimension": 2, "input_dimension": 1, "horizon": 10, "step": 0,
  "nominal_state": [10, 0]})";

constexpr const char* kRun = R"({"run": 3, "satisfied": [[true, false], [true, true]], "cost": 12.5,
  "failed_steps": 1, "solve_time_ms": [1.5, 2.5]})";

TEST(ControllerCodecDecode, ContractExamples) {
  StatusOr<ControllerCreateRequest> controller = DecodeControllerCreateRequest(Parse(kControllerPExp));
  ASSERT_TRUE(controller.ok()) << controller.status().ToString();
  const ControllerBodySpec& body = controller->controller;
  EXPECT_EQ(body.system.B, (Matrix{{0.5}, {1}}));
  EXPECT_EQ(body.horizon, 10);
  ASSERT_EQ(body.constraints.size(), 1u);
  EXPECT_EQ(body.constraints[0].method.name, "kernel");
  EXPECT_EQ(std::get<ExpressionSpec>(body.constraints[0].constraint).expr, "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2");
  ASSERT_TRUE(body.input_bounds.has_value());
  EXPECT_EQ(body.input_bounds->upper, Vector{10});
  EXPECT_EQ(std::get<GaussianNoiseSpec>(body.noise).covariance, (Matrix{{0.1, 0}, {0, 0.1}}));
  EXPECT_EQ(std::get<ScenarioCountSpec>(body.scenarios).count, 34);
  EXPECT_EQ(body.seed, 1u);
  EXPECT_FALSE(body.stationary);
  EXPECT_FALSE(controller->deadline_ms.has_value());
  // Absent options are the defaults.
  EXPECT_EQ(body.options.time_limit_s, 10);
  EXPECT_EQ(body.options.solver, "auto");
  EXPECT_EQ(body.options.real_time_iterations, 0);

  StatusOr<ExperimentCreateRequest> experiment = DecodeExperimentCreateRequest(Parse(kExperimentKernel));
  ASSERT_TRUE(experiment.ok()) << experiment.status().ToString();
  const auto& level = std::get<ScenarioLevelSpec>(experiment->controller.scenarios);
  EXPECT_EQ(level.level, 0.85);
  EXPECT_EQ(level.bound, "simplified");
  EXPECT_EQ(level.dimension, 0);
  EXPECT_EQ(experiment->plant.mismatch_lambda, 0.1);
  EXPECT_TRUE(experiment->plant.mismatch_pattern.empty());
  EXPECT_FALSE(experiment->plant.noise.has_value());
  EXPECT_EQ(experiment->runs, 5);
  EXPECT_EQ(experiment->steps, 20);

  EXPECT_TRUE(DecodeStepResponse(Parse(kStepResponse)).ok());
  EXPECT_TRUE(DecodeExperimentView(Parse(kExperimentDone)).ok());
  EXPECT_TRUE(DecodeControllerView(Parse(kControllerView)).ok());
  EXPECT_TRUE(DecodeClosedLoopRun(Parse(kRun)).ok());
}

ControllerBodySpec FullBody() {
  ControllerBodySpec body;
  body.system = {{{1, 1}, {0, 1}}, {{0.5}, {1}}};
  body.cost = {{{1, 0}, {0, 1}}, {{1}}};
  body.horizon = 7;
  MethodSpec kernel;
  kernel.name = "kernel";
  kernel.epsilon = 0.25;
  kernel.bandwidth = 0.7;
  kernel.grid = GridSpec{9, 0.5};
  body.constraints.push_back({ExpressionSpec{"abs(x2 + xi2) - 3"}, kernel});
  MethodSpec gradient;
  gradient.name = "gradient";
  gradient.epsilon = 0.1;
  body.constraints.push_back({LinearSpec{{1, 0}, {}, 4}, gradient});
  body.input_bounds = InputBoundsSpec{{-10}, {10}};
  body.noise = BootstrapNoiseSpec{{{0.1, -0.2}, {0.3, 0.4}}};
  body.scenarios = ScenarioLevelSpec{0.9, 0.05, "exact", 3};
  body.initial_state = {10, 0.1234567890123456789};
  body.seed = 18446744073709551615ull;  // the largest seed
  body.stationary = true;
  body.options = SolveOptionsSpec{1e-10, 50, 0.5, 0, "ipopt", 5};
  return body;
}

TEST(ControllerCodecRoundTrip, Requests) {
  ControllerCreateRequest full{FullBody(), 2500};
  ExpectRoundTrip(full, DecodeControllerCreateRequest);
  ControllerCreateRequest adaptive = full;
  adaptive.controller.adaptation = AdaptationSpec{"radius_and_refresh", 30, {"lemma1", 0.05, 500, 0.01, 0.8, 300}, {5}};
  ExpectRoundTrip(adaptive, DecodeControllerCreateRequest);
  adaptive.controller.adaptation = AdaptationSpec{};  // every default, encoded explicitly
  ExpectRoundTrip(adaptive, DecodeControllerCreateRequest);

  ControllerCreateRequest minimal;
  minimal.controller.system = {{{2}}, {{1}}};
  minimal.controller.cost = {{{1}}, {{1}}};
  minimal.controller.noise = GaussianNoiseSpec{{{0.5}}};
  minimal.controller.scenarios = ScenarioCountSpec{3};
  minimal.controller.initial_state = {1};
  ExpectRoundTrip(minimal, DecodeControllerCreateRequest);

  ControllerCreateRequest samples = minimal;
  samples.controller.scenarios = ScenarioSamplesSpec{{{0.1}, {-0.2}, {0.3}}};
  samples.controller.input_bounds = InputBoundsSpec{{}, {2}};  // one side only
  ExpectRoundTrip(samples, DecodeControllerCreateRequest);

  ExpectRoundTrip(StepRequest{{1.5, -2.25}}, DecodeStepRequest);
  ExpectRoundTrip(ResetRequest{{10, 0}}, DecodeResetRequest);

  ExperimentCreateRequest experiment;
  experiment.controller = FullBody();
  experiment.controller.scenarios = ScenarioCountSpec{34};
  experiment.plant = PlantSpec{0.075, {{1, 1}, {1, 1}}, {{0.4}, {1.1}}, GaussianNoiseSpec{{{0.2, 0}, {0, 0.2}}}};
  experiment.runs = 400;
  experiment.steps = 20;
  ExpectRoundTrip(experiment, DecodeExperimentCreateRequest);
  experiment.plant = PlantSpec{0.1, {}, {}, std::nullopt};
  ExpectRoundTrip(experiment, DecodeExperimentCreateRequest);
  experiment.controller.adaptation = AdaptationSpec{"auto", 20, {}, {20}};
  ExpectRoundTrip(experiment, DecodeExperimentCreateRequest);
}

TEST(ControllerCodecRoundTrip, Responses) {
  ControllerView view{"c-7f3a9e", {{-0.43448324327595583, -1.0284659329503845}}, {{2.5, 1.1}, {1.1, 2.6}}, 34, 2,
                      1, 10, 3, {8.3, -3.4}};
  ExpectRoundTrip(view, DecodeControllerView);
  ControllerView bare = view;
  bare.terminal_P.clear();
  bare.nominal_state.clear();
  ExpectRoundTrip(bare, DecodeControllerView);
  ExpectRoundTrip(ControllerList{{view, bare}}, DecodeControllerList);
  ExpectRoundTrip(ControllerList{}, DecodeControllerList);

  StepResponse step{4,  {-3.4},  {-3.1}, {10, 0}, {{10, 0}, {8.3, -3.4}}, "time_limit",
                    true, 15.25, 14, 276.558784802708, "sqp", 1.5e-7, std::nullopt};
  ExpectRoundTrip(step, DecodeStepResponse);
  step.adaptation = AdaptationReportModel{{0.25, 0}, 0.125, 0.0625, "mixed", 3};
  ExpectRoundTrip(step, DecodeStepResponse);

  ClosedLoopResultModel result{2, 5, 0.5, 0.1, {0.9, 0.6}, {1, 0.5, 0.5, 0, 0.5}, 393.5, 2.49, 1, 436.6, 1434.1,
                               {}, {}, std::nullopt};
  ExperimentView running{"e-51c2d0", "running", 0.4, 5, 2, 20, result, std::nullopt};
  ExpectRoundTrip(running, DecodeExperimentView);
  ExperimentView failed{"e-1", "failed", 0, 5, 0, 20, std::nullopt,
                        ProblemDetails{"urn:drc:problem:invalid-argument", "Invalid argument", 422,
                                       "must be square", "/system/A", std::nullopt}};
  ExpectRoundTrip(failed, DecodeExperimentView);
  ExpectRoundTrip(ExperimentList{{running, failed}}, DecodeExperimentList);
  result.radius_by_step = {0.1, 0.2, 0.3, 0.3, 0.3};
  result.refreshed_by_step = {0, 0.5, 1, 1, 1};
  ExpectRoundTrip(result, DecodeClosedLoopResult);
  result.trajectories = TrajectorySampleModel{{0, 1},
                                              2,
                                              {{{10, 0}, {8, -1}, {7, 0.5}}, {{10, 0}, {8.5, -1}, {7.5, 0}}},
                                              {{{10, 0}, {8, -1}, {7, 0}}, {{10, 0}, {8, -1}, {7, 0}}},
                                              {{{-1}, {0.25}}, {{-1.5}, {0}}}};
  ExpectRoundTrip(result, DecodeClosedLoopResult);

  ClosedLoopRunModel run{3, {{true, false}, {true, true}}, 12.5, 1, {1.5, 2.5}, {}, {}, {}, {}, {}, 1};
  ExpectRoundTrip(run, DecodeClosedLoopRun);
  run.states = {{10, 0}, {9, -1}, {8, -1}};
  run.nominal = {{10, 0}, {9.1, -1}, {8.1, -1}};
  run.inputs = {{-1}, {0.5}};
  ExpectRoundTrip(run, DecodeClosedLoopRun);
  run.radius = {0.5, 0.25};
  run.refreshed = {0, 1};
  ExpectRoundTrip(run, DecodeClosedLoopRun);
  run.trajectory_stride = 3;
  ExpectRoundTrip(run, DecodeClosedLoopRun);
  // No constraints: T empty rows.
  ExpectRoundTrip(ClosedLoopRunModel{0, {{}, {}}, 1, 0, {1, 1}, {}, {}, {}, {}, {}, 1}, DecodeClosedLoopRun);
}

TEST(ControllerCodecRoundTrip, NonFiniteResponseNumbersTravelAsNull) {
  StepResponse step{0,       {1}, {1}, {0}, {{0}}, "numerical_error", true, 1, 3, std::nan(""), "ipopt",
                    std::nan(""), std::nullopt};
  const json encoded = Parse(Encode(step).dump());
  EXPECT_TRUE(encoded["objective"].is_null());
  EXPECT_TRUE(encoded["kkt_residual"].is_null());
  StatusOr<StepResponse> decoded = DecodeStepResponse(encoded);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_TRUE(std::isnan(decoded->objective));
  EXPECT_TRUE(std::isnan(decoded->kkt_residual));

  ClosedLoopResultModel result;
  result.mean_cost = std::numeric_limits<double>::infinity();
  StatusOr<ClosedLoopResultModel> decoded_result = DecodeClosedLoopResult(Parse(Encode(result).dump()));
  ASSERT_TRUE(decoded_result.ok()) << decoded_result.status().ToString();
  EXPECT_TRUE(std::isnan(decoded_result->mean_cost));
}

TEST(ControllerCodecDecode, NonFiniteRequestNumbersAreRejected) {
  json document = Parse(kControllerPExp);
  document["system"]["A"][1][0] = std::numeric_limits<double>::quiet_NaN();
  StatusOr<ControllerCreateRequest> decoded = DecodeControllerCreateRequest(document);
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().field(), "/system/A/1/0");
  EXPECT_EQ(decoded.status().message(), "must be a finite number");
  // Duplicate keys never reach the decoder.
  StatusOr<json> duplicate = ParseJson(R"({"x": [1], "x": [2]})");
  ASSERT_FALSE(duplicate.ok());
  EXPECT_EQ(duplicate.status().field(), "/x");
}

// ---- bad inputs --------------------------------------------------------------

const Decoder kController = StatusOf<DecodeControllerCreateRequest>;
const Decoder kExperiment = StatusOf<DecodeExperimentCreateRequest>;
const Decoder kStep = StatusOf<DecodeStepRequest>;
const Decoder kReset = StatusOf<DecodeResetRequest>;
const Decoder kStepAnswer = StatusOf<DecodeStepResponse>;
const Decoder kExperimentAnswer = StatusOf<DecodeExperimentView>;
const Decoder kRunAnswer = StatusOf<DecodeClosedLoopRun>;

constexpr const char* kStepBody = R"({"x": [1, 2]})";
constexpr const char* kResetBody = R"({"initial_state": [10, 0]})";

const BadInput kBadInputs[] = {
    // top level
    {kController, kControllerPExp, "/colour", "1", "/colour", "unknown field"},
    {kController, kControllerPExp, "/system", kRemove, "/system", "is required"},
    {kController, kControllerPExp, "/noise", kRemove, "/noise", "is required"},
    {kController, kControllerPExp, "/initial_state", kRemove, "/initial_state", "is required"},
    {kController, kControllerPExp, "/initial_state", "[]", "/initial_state", "must not be empty"},
    {kController, kControllerPExp, "/initial_state/1", R"("0")", "/initial_state/1", "must be a number"},
    // system and cost
    {kController, kControllerPExp, "/system/A/1/0", "null", "/system/A/1/0", "must be a number"},
    {kController, kControllerPExp, "/system/A/1", "[0]", "/system/A/1", "has 1 entries but row 0 has 2"},
    {kController, kControllerPExp, "/system/A", "[[1, 1]]", "/system/A", "must be square, is 1 x 2"},
    {kController, kControllerPExp, "/system/B", "[[0.5]]", "/system/B", "has 1 rows but A has 2"},
    {kController, kControllerPExp, "/system/C", "[[1]]", "/system/C", "unknown field"},
    {kController, kControllerPExp, "/cost/R", "[[1, 0]]", "/cost/R", "must be square, is 1 x 2"},
    {kController, kControllerPExp, "/cost/Q", "[]", "/cost/Q", "must not be empty"},
    // horizon, seed, flags
    {kController, kControllerPExp, "/horizon", "0", "/horizon", "must be between 1 and 200"},
    {kController, kControllerPExp, "/horizon", "201", "/horizon", "must be between 1 and 200"},
    {kController, kControllerPExp, "/horizon", "2.5", "/horizon", "must be an integer"},
    {kController, kControllerPExp, "/seed", "-1", "/seed", "must be >= 0"},
    {kController, kControllerPExp, "/seed", "1e30", "/seed", "must be <= 18446744073709551615"},
    {kController, kControllerPExp, "/stationary", "1", "/stationary", "must be true or false"},
    {kController, kControllerPExp, "/deadline_ms", "0", "/deadline_ms", "must be between 1 and 3600000"},
    {kController, kControllerPExp, "/options/time_limit_s", "0", "/options/time_limit_s", "must be > 0"},
    {kController, kControllerPExp, "/options/iterations", "3", "/options/iterations", "unknown field"},
    {kController, kControllerPExp, "/options/solver", R"("SQP")", "/options/solver",
     "must be one of auto, sqp, ipopt"},
    {kController, kControllerPExp, "/options/real_time_iterations", "2.5", "/options/real_time_iterations",
     "must be an integer"},
    // constraints: the embedded decoders report from this document's root
    {kController, kControllerPExp, "/constraints/0/method/epsilon", "-0.1", "/constraints/0/method/epsilon",
     "must be in [0, 100]"},
    {kController, kControllerPExp, "/constraints/0/method/name", R"("lasso")", "/constraints/0/method/name",
     "must be one of scenario, gradient, kernel, rkhs_norm"},
    {kController, kControllerPExp, "/constraints/0/constraint/expr", R"("")", "/constraints/0/constraint/expr",
     "must not be empty"},
    {kController, kControllerPExp, "/constraints/0/method", kRemove, "/constraints/0/method", "is required"},
    {kController, kControllerPExp, "/constraints/0/scenarios", "[[1]]", "/constraints/0/scenarios",
     "unknown field"},
    {kController, kControllerPExp, "/constraints", "{}", "/constraints", "must be an array"},
    // adaptation
    {kController, kControllerPExp, "/adaptation", R"({"mode": "sometimes"})", "/adaptation/mode",
     "must be one of off, auto, radius, refresh, radius_and_refresh"},
    {kController, kControllerPExp, "/adaptation", R"({"mode": "auto", "windows": 3})", "/adaptation/windows",
     "unknown field"},
    {kController, kControllerPExp, "/adaptation", R"({"window": 1})", "/adaptation/window",
     "must be between 2 and 2000"},
    {kController, kControllerPExp, "/adaptation", R"({"radius": {"alpha": 1}})", "/adaptation/radius/alpha",
     "must be in (0, 1)"},
    {kController, kControllerPExp, "/adaptation", R"({"radius": {"concentration": "hoeffding"}})",
     "/adaptation/radius/concentration", "must be one of lemma1, bootstrap"},
    {kController, kControllerPExp, "/adaptation", R"({"radius": {"floor": 0.5, "ceiling": 0.25}})",
     "/adaptation/radius/ceiling", "must be at least the floor"},
    {kController, kControllerPExp, "/adaptation", R"({"radius": {"floor": 2}})", "/adaptation/radius/floor",
     "must be at most the ceiling"},
    {kController, kControllerPExp, "/adaptation", R"({"radius": {"resamples": 0}})", "/adaptation/radius/resamples",
     "must be between 1 and 10000"},
    {kController, kControllerPExp, "/adaptation", R"({"radius": {"model_samples": 1}})",
     "/adaptation/radius/model_samples", "must be between 2 and 1000"},
    {kController, kControllerPExp, "/adaptation", R"({"window": 5, "refresh": {"min_window": 6}})",
     "/adaptation/refresh/min_window", "must be at most the window (5)"},
    {kController, kControllerPExp, "/adaptation", R"({"window": 5})", "/adaptation/window",
     "must be at least refresh.min_window (10)"},
    {kExperiment, kExperimentKernel, "/adaptation", R"({"refresh": {"size": 3}})", "/adaptation/refresh/size",
     "unknown field"},
    // input bounds
    {kController, kControllerPExp, "/input_bounds/upper", "[10, 11]", "/input_bounds/upper",
     "has 2 entries but lower has 1"},
    {kController, kControllerPExp, "/input_bounds/upper/0", "-11", "/input_bounds/upper/0",
     "must be at least the lower bound"},
    {kController, kControllerPExp, "/input_bounds/lower", "[]", "/input_bounds/lower", "must not be empty"},
    // noise
    {kController, kControllerPExp, "/noise", "{}", "/noise", "must have exactly one of covariance, samples"},
    {kController, kControllerPExp, "/noise/samples", "[[0.1, 0.2]]", "/noise",
     "must have exactly one of covariance, samples"},
    {kController, kControllerPExp, "/noise/covariance", "[[0.1, 0]]", "/noise/covariance",
     "must be square, is 1 x 2"},
    {kController, kControllerPExp, "/noise", R"({"samples": [[0.1], [0.2, 0.3]]})", "/noise/samples/1",
     "has 2 entries but row 0 has 1"},
    {kController, kControllerPExp, "/noise", R"({"samples": [[1], [2]], "rate": 1})", "/noise/rate",
     "unknown field"},
    // scenarios
    {kController, kControllerPExp, "/scenarios", "{}", "/scenarios",
     "must have one of count, level and beta, error_samples"},
    {kController, kControllerPExp, "/scenarios/count", "0", "/scenarios/count", "must be between 1 and 100000"},
    {kController, kControllerPExp, "/scenarios/count", "100001", "/scenarios/count",
     "must be between 1 and 100000"},
    {kController, kControllerPExp, "/scenarios/level", "0.85", "/scenarios/level", "unknown field"},
    {kController, kControllerPExp, "/scenarios", R"({"level": 0.85})", "/scenarios/beta", "is required"},
    {kController, kControllerPExp, "/scenarios", R"({"level": 1, "beta": 0.15})", "/scenarios/level",
     "must be in (0, 1)"},
    {kController, kControllerPExp, "/scenarios", R"({"level": 0.85, "beta": 0.15, "bound": "loose"})",
     "/scenarios/bound", "must be one of simplified, exact"},
    {kController, kControllerPExp, "/scenarios", R"({"level": 0.85, "beta": 0.15, "dimension": -1})",
     "/scenarios/dimension", "must be >= 0"},
    {kController, kControllerPExp, "/scenarios", R"({"error_samples": []})", "/scenarios/error_samples",
     "must not be empty"},
    {kController, kControllerPExp, "/scenarios", R"({"error_samples": [[0.1, 0], [0.2]]})",
     "/scenarios/error_samples/1", "has 1 entries but row 0 has 2"},
    {kController, kControllerPExp, "/scenarios", R"({"error_samples": [[0.1, 0]], "count": 3})",
     "/scenarios/error_samples", "unknown field"},
    // experiments
    {kExperiment, kExperimentKernel, "/plant", kRemove, "/plant", "is required"},
    {kExperiment, kExperimentKernel, "/plant/mismatch_lambda", kRemove, "/plant/mismatch_lambda", "is required"},
    {kExperiment, kExperimentKernel, "/plant/mismatch_pattern", "[[1, 0]]", "/plant/mismatch_pattern",
     "must be square, is 1 x 2"},
    {kExperiment, kExperimentKernel, "/plant/noise", "{}", "/plant/noise",
     "must have exactly one of covariance, samples"},
    {kExperiment, kExperimentKernel, "/runs", "0", "/runs", "must be >= 1"},
    {kExperiment, kExperimentKernel, "/steps", "100000", "/steps", "must be between 1 and 99999"},
    {kExperiment, kExperimentKernel, "/steps", "99995", "/steps", "plus the horizon must be at most 100000"},
    {kExperiment, kExperimentKernel, "/deadline_ms", "1000", "/deadline_ms", "unknown field"},
    {kExperiment, kExperimentKernel, "/scenarios", R"({"error_samples": [[0.1, 0]]})", "/scenarios/error_samples",
     "only allowed for controllers; an experiment samples its scenarios per run"},
    {kExperiment, kExperimentKernel, "/scenarios", "{}", "/scenarios", "must have one of count, level and beta"},
    // step and reset
    {kStep, kStepBody, "/x", kRemove, "/x", "is required"},
    {kStep, kStepBody, "/x/1", "true", "/x/1", "must be a number"},
    {kStep, kStepBody, "/y", "[1]", "/y", "unknown field"},
    {kReset, kResetBody, "/initial_state", "[]", "/initial_state", "must not be empty"},
    // responses
    {kStepAnswer, kStepResponse, "/status", R"("done")", "/status",
     "must be one of optimal, infeasible, iteration_limit, time_limit, numerical_error, cancelled"},
    {kStepAnswer, kStepResponse, "/fallback", kRemove, "/fallback", "is required"},
    {kStepAnswer, kStepResponse, "/solver", R"("auto")", "/solver", "must be one of sqp, ipopt"},
    {kStepAnswer, kStepResponse, "/kkt_residual", kRemove, "/kkt_residual", "is required"},
    {kExperimentAnswer, kExperimentDone, "/progress", "1.5", "/progress", "must be in [0, 1]"},
    {kExperimentAnswer, kExperimentDone, "/result/satisfaction_by_step/3", "2", "/result/satisfaction_by_step/3",
     "must be in [0, 1]"},
    {kRunAnswer, kRun, "/satisfied/1", "[true]", "/satisfied/1", "has 1 entries but row 0 has 2"},
    {kRunAnswer, kRun, "/satisfied/0/0", "1", "/satisfied/0/0", "must be true or false"},
};

TEST(ControllerCodecBadInput, BaseDocumentsAreValid) {
  for (auto [decode, base] :
       {std::pair{kController, kControllerPExp}, std::pair{kExperiment, kExperimentKernel},
        std::pair{kStep, kStepBody}, std::pair{kReset, kResetBody}, std::pair{kStepAnswer, kStepResponse},
        std::pair{kExperimentAnswer, kExperimentDone}, std::pair{kRunAnswer, kRun}}) {
    Status status = decode(Parse(base));
    EXPECT_TRUE(status.ok()) << status.ToString() << " in " << base;
  }
}

TEST(ControllerCodecBadInput, EachEditFailsAtTheExpectedField) { ExpectEachEditFailsAtItsField(kBadInputs); }

TEST(ControllerCodecBadInput, WholeDocumentOfTheWrongType) {
  for (Decoder decode : {kController, kExperiment, kStep, kReset, kStepAnswer, kExperimentAnswer, kRunAnswer}) {
    Status status = decode(json::array());
    EXPECT_EQ(status.field(), "");
    EXPECT_EQ(status.message(), "must be an object");
  }
}

}  // namespace
}  // namespace drc::api
