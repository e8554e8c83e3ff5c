#pragma once

// What the JSON codec tests of api/ share (json_codec_test.cc and
// controller_codec_test.cc are one test binary): comparisons for the model's
// plain-data structs, the text round trip, and the table of single-edit bad
// inputs. Test code only; nothing outside *_test.cc includes it.

#include <string>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "api/controller_model.h"
#include "api/model.h"
#include "common/json_parse.h"
#include "common/status.h"

namespace drc::api {
// The model has no comparisons (it is plain data for several transports);
// the round trips need them. They stand in drc::api, beside the types,
// because the comparisons of std::vector, std::optional and std::variant
// find them only there (argument-dependent lookup), and they are inline
// because every test file of the binary includes them.
#define DRC_TEST_EQUALITY(Type, ...)                                       \
  inline bool operator==(const Type& left, const Type& right) {            \
    auto tie = [](const Type& v) { return std::tie(__VA_ARGS__); };        \
    return tie(left) == tie(right);                                        \
  }
// The stateless requests and answers (api/model.h).
DRC_TEST_EQUALITY(LinearSpec, v.a, v.g, v.b)
DRC_TEST_EQUALITY(ExpressionSpec, v.expr)
DRC_TEST_EQUALITY(SvmSpec, v.support_vectors, v.coefficients, v.intercept, v.gamma)
DRC_TEST_EQUALITY(LayerSpec, v.weights, v.bias, v.activation)
DRC_TEST_EQUALITY(MlpSpec, v.layers)
DRC_TEST_EQUALITY(GridSpec, v.points_per_dim, v.margin)
DRC_TEST_EQUALITY(MethodSpec, v.name, v.epsilon, v.bandwidth, v.grid)
DRC_TEST_EQUALITY(TightenRequest, v.constraint, v.scenarios, v.method, v.points)
DRC_TEST_EQUALITY(KernelCertificateModel, v.f0, v.alpha, v.bandwidth, v.support_points, v.rkhs_norm)
DRC_TEST_EQUALITY(TightenPoint, v.x, v.scenario_value, v.regularizer, v.robust_value, v.satisfied,
                  v.argmax_scenario, v.gradient, v.certificate, v.status)
DRC_TEST_EQUALITY(LinearTightening, v.a, v.b_tightened, v.status)
DRC_TEST_EQUALITY(TightenResponse, v.method, v.epsilon, v.scenario_count, v.linear, v.points)
DRC_TEST_EQUALITY(VariablesSpec, v.dimension, v.lower, v.upper, v.initial)
DRC_TEST_EQUALITY(QuadraticObjective, v.H, v.c, v.constant)
DRC_TEST_EQUALITY(ObjectiveSpec, v.expr, v.quadratic)
DRC_TEST_EQUALITY(ProgramConstraintSpec, v.constraint, v.scenarios, v.method, v.variables, v.equality)
DRC_TEST_EQUALITY(SolveOptionsSpec, v.tolerance, v.max_iterations, v.time_limit_s, v.print_level, v.solver,
                  v.real_time_iterations)
DRC_TEST_EQUALITY(SolveRequest, v.variables, v.objective, v.constraints, v.options)
DRC_TEST_EQUALITY(ConstraintReport, v.robust_value, v.slack, v.satisfied)
DRC_TEST_EQUALITY(SolveResponse, v.status, v.x, v.objective, v.constraints, v.iterations, v.solve_time_ms,
                  v.solver, v.kkt_residual)
DRC_TEST_EQUALITY(ScenarioCountRequest, v.level, v.beta, v.dimension)
DRC_TEST_EQUALITY(ScenarioCountResponse, v.simplified_bound, v.simplified, v.exact)
DRC_TEST_EQUALITY(MmdRequest, v.x, v.y, v.bandwidth)
DRC_TEST_EQUALITY(MmdResponse, v.mmd2_unbiased, v.mmd, v.bandwidth)
DRC_TEST_EQUALITY(ShiftSpec, v.train, v.test, v.bandwidth)
DRC_TEST_EQUALITY(RadiusRequest, v.n, v.alpha, v.kernel_bound, v.shift, v.method, v.samples, v.resamples,
                  v.bandwidth, v.seed)
DRC_TEST_EQUALITY(RadiusResponse, v.epsilon, v.concentration, v.shift_mmd, v.method, v.resamples, v.bandwidth)
// The controllers and experiments (api/controller_model.h).
DRC_TEST_EQUALITY(SystemSpec, v.A, v.B)
DRC_TEST_EQUALITY(CostSpec, v.Q, v.R)
DRC_TEST_EQUALITY(StateConstraintSpec, v.constraint, v.method)
DRC_TEST_EQUALITY(InputBoundsSpec, v.lower, v.upper)
DRC_TEST_EQUALITY(GaussianNoiseSpec, v.covariance)
DRC_TEST_EQUALITY(BootstrapNoiseSpec, v.samples)
DRC_TEST_EQUALITY(ScenarioCountSpec, v.count)
DRC_TEST_EQUALITY(ScenarioLevelSpec, v.level, v.beta, v.bound, v.dimension)
DRC_TEST_EQUALITY(ScenarioSamplesSpec, v.error_samples)
DRC_TEST_EQUALITY(OnlineRadiusSpec, v.concentration, v.alpha, v.resamples, v.floor, v.ceiling, v.model_samples)
DRC_TEST_EQUALITY(ScenarioRefreshSpec, v.min_window)
DRC_TEST_EQUALITY(AdaptationSpec, v.mode, v.window, v.radius, v.refresh)
DRC_TEST_EQUALITY(AdaptationReportModel, v.radius, v.shift, v.concentration, v.scenario_source, v.window)
DRC_TEST_EQUALITY(ControllerBodySpec, v.system, v.cost, v.horizon, v.constraints, v.input_bounds, v.noise,
                  v.scenarios, v.initial_state, v.seed, v.stationary, v.options, v.adaptation)
DRC_TEST_EQUALITY(ControllerCreateRequest, v.controller, v.deadline_ms)
DRC_TEST_EQUALITY(StepRequest, v.x)
DRC_TEST_EQUALITY(ResetRequest, v.initial_state)
DRC_TEST_EQUALITY(PlantSpec, v.mismatch_lambda, v.mismatch_pattern, v.B, v.noise)
DRC_TEST_EQUALITY(ExperimentCreateRequest, v.controller, v.plant, v.runs, v.steps)
DRC_TEST_EQUALITY(ControllerView, v.id, v.gain_K, v.terminal_P, v.scenario_count, v.state_dimension,
                  v.input_dimension, v.horizon, v.step, v.nominal_state)
DRC_TEST_EQUALITY(ControllerList, v.controllers)
DRC_TEST_EQUALITY(StepResponse, v.step, v.u, v.v, v.nominal_state, v.predicted_nominal, v.status, v.fallback,
                  v.solve_time_ms, v.iterations, v.objective, v.solver, v.kkt_residual, v.adaptation)
DRC_TEST_EQUALITY(ClosedLoopResultModel, v.runs, v.steps, v.satisfaction, v.standard_error,
                  v.satisfaction_by_constraint, v.satisfaction_by_step, v.mean_cost, v.cost_standard_error,
                  v.failed_steps, v.solve_time_p50_ms, v.solve_time_p99_ms, v.radius_by_step, v.refreshed_by_step)
DRC_TEST_EQUALITY(ProblemDetails, v.type, v.title, v.status, v.detail, v.field, v.instance)
DRC_TEST_EQUALITY(ExperimentView, v.id, v.status, v.progress, v.runs, v.runs_done, v.steps, v.result, v.error)
DRC_TEST_EQUALITY(ExperimentList, v.experiments)
DRC_TEST_EQUALITY(ClosedLoopRunModel, v.run, v.satisfied, v.cost, v.failed_steps, v.solve_time_ms, v.states,
                  v.nominal, v.inputs, v.radius, v.refreshed)
#undef DRC_TEST_EQUALITY

namespace testing {

/// Parses `text` with the strict parser of drcd (common/json_parse.h); a
/// failure is a test failure and yields null.
inline nlohmann::json Parse(const std::string& text) {
  StatusOr<nlohmann::json> parsed = ParseJson(text);
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString() << " in " << text;
  return parsed.ok() ? *parsed : nlohmann::json();
}

/// Encode -> text -> ParseJson -> `decode`, so that number formatting and the
/// strict parser are part of every round trip; expects the model back and
/// the same document from it. `decode` is one of the codecs' decoders.
template <typename T, typename Decoder>
void ExpectRoundTrip(const T& original, Decoder decode) {
  const std::string text = Encode(original).dump();
  StatusOr<T> decoded = decode(Parse(text));
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString() << " in " << text;
  EXPECT_TRUE(*decoded == original) << text;
  EXPECT_EQ(Encode(*decoded), Encode(original));
}

/// A decoder seen only through the verdict it gives.
using Decoder = Status (*)(const nlohmann::json&);
/// The Decoder of `DecodeFunction` (a `StatusOr<T>(const json&)` decoder).
template <auto DecodeFunction>
Status StatusOf(const nlohmann::json& value) {
  return DecodeFunction(value).status();
}

/// The edit value of a BadInput that removes the field instead.
inline constexpr const char* kRemove = "<remove>";

/// A valid document, one edit (replace or remove the value at a JSON
/// pointer; "" replaces the whole document), and the error it must produce.
struct BadInput {
  Decoder decode;          ///< the decoder under test
  const char* base;        ///< a document `decode` accepts
  const char* edit_at;     ///< JSON pointer of the edit
  const char* edit_value;  ///< JSON text put there, or kRemove
  const char* field;       ///< the pointer the error must name
  const char* message;     ///< the message it must carry
};

/// `input.base` with `input`'s edit applied.
inline nlohmann::json Edited(const BadInput& input) {
  nlohmann::json document = Parse(input.base);
  const nlohmann::json::json_pointer at(input.edit_at);
  if (std::string(input.edit_value) == kRemove) {
    document.at(at.parent_pointer()).erase(at.back());
  } else {
    document[at] = Parse(input.edit_value);
  }
  return document;
}

/// Expects every edited document to be refused with kInvalidArgument at its
/// field with its message.
template <typename Inputs>
void ExpectEachEditFailsAtItsField(const Inputs& inputs) {
  for (const BadInput& input : inputs) {
    const nlohmann::json document = Edited(input);
    SCOPED_TRACE(document.dump());
    Status status = input.decode(document);
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(status.field(), input.field);
    EXPECT_EQ(status.message(), input.message);
  }
}

}  // namespace testing
}  // namespace drc::api
