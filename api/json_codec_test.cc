#include "api/json_codec.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/codec_test_support.h"

namespace drc::api {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using namespace api::testing;  // Parse, ExpectRoundTrip, the BadInput table

// ---- sample values ---------------------------------------------------------

LinearSpec Linear(bool with_g) {
  LinearSpec linear{{1.0, -2.5}, {}, 3};
  if (with_g) linear.g = {0.5, 0.25, 1e-12};
  return linear;
}
SvmSpec Svm() { return SvmSpec{{{0, 0}, {1.5, -1}, {0.1, 0.2}}, {1, -0.5, 0.25}, 0.1, 0.5}; }
MlpSpec Mlp() {
  return MlpSpec{{LayerSpec{{{1, 2}, {3, 4}, {5, 6}}, {0.1, 0.2, 0.3}, "tanh"},
                  LayerSpec{{{1, -1, 0.5}}, {0}, "identity"}}};
}
MethodSpec Method(const std::string& name) {
  MethodSpec method;
  method.name = name;
  method.epsilon = name == "scenario" ? 0 : 0.2;
  return method;
}
MethodSpec KernelMethod(bool with_options) {
  MethodSpec method = Method("kernel");
  if (with_options) {
    method.bandwidth = 0.75;
    method.grid = GridSpec{9, 0.5};
  }
  return method;
}
// A bootstrap radius request: 3 two-dimensional samples, every field set.
RadiusRequest BootstrapRadius(std::optional<double> bandwidth, std::uint64_t seed) {
  RadiusRequest request;
  request.method = "bootstrap";
  request.samples = {{0, 0}, {1, 0.5}, {-0.25, 2}};
  request.n = 3;
  request.alpha = 0.15;
  request.resamples = 500;
  request.bandwidth = bandwidth;
  request.seed = seed;
  return request;
}
RadiusResponse BootstrapAnswer() {
  RadiusResponse response{0.45, 0.35, 0.1};
  response.method = "bootstrap";
  response.resamples = 200;
  response.bandwidth = 0.8;
  return response;
}
KernelCertificateModel Certificate() {
  return KernelCertificateModel{-0.5, {0.1, -0.2}, 0.75, {{0, 0}, {1, 1}, {2, 2}}, 1.25};
}

// ---- round trips -----------------------------------------------------------

TEST(JsonCodecRoundTrip, TightenRequestEveryConstraintAndMethod) {
  std::vector<ConstraintSpec> constraints = {Linear(true), Linear(false),
                                             ExpressionSpec{"exp(0.1*(x1+xi1)) - x2 - xi2 - 5"},
                                             Svm(), Mlp()};
  std::vector<MethodSpec> methods = {Method("scenario"), Method("gradient"), KernelMethod(true),
                                     KernelMethod(false), Method("rkhs_norm")};
  for (const ConstraintSpec& constraint : constraints) {
    for (const MethodSpec& method : methods) {
      TightenRequest request{constraint, {{0.1, 0.2}, {-0.3, 0.4}}, method, {{1, 2}, {3, 4}}};
      ExpectRoundTrip(request, DecodeTightenRequest);
    }
  }
  TightenRequest without_points{Linear(false), {{1}}, Method("gradient"), {}};
  ExpectRoundTrip(without_points, DecodeTightenRequest);
}

TEST(JsonCodecRoundTrip, SolveRequestFullAndMinimal) {
  SolveRequest full;
  full.variables = VariablesSpec{3, {-1, -2, -3}, {1, 2, 3}, {0, 0.5, 0}};
  full.objective.quadratic = QuadraticObjective{{{2, 0, 0}, {0, 2, 0}, {0, 0, 1}}, {1, 0, -1}, 4};
  ProgramConstraintSpec robust{Svm(), {{0.1, 0.1}, {0.2, 0.3}}, KernelMethod(true), {2, 0}, false};
  ProgramConstraintSpec plain{Linear(false), {}, MethodSpec{}, {}, true};
  ProgramConstraintSpec defaulted_method{ExpressionSpec{"x1 - xi1"}, {{1}}, MethodSpec{}, {}, false};
  full.constraints = {robust, plain, defaulted_method};
  full.options = SolveOptionsSpec{1e-10, 50, 2.5, 5, "sqp", 3};
  ExpectRoundTrip(full, DecodeSolveRequest);

  SolveRequest minimal;
  minimal.variables.dimension = 1;
  minimal.objective.expr = "(x1 - 2)^2";
  ExpectRoundTrip(minimal, DecodeSolveRequest);
}

TEST(JsonCodecRoundTrip, StatisticsRequests) {
  ExpectRoundTrip(ScenarioCountRequest{0.9, 0.01, 5}, DecodeScenarioCountRequest);
  ExpectRoundTrip(MmdRequest{{{0, 0}, {1, 1}}, {{0, 1}, {1, 0}, {2, 2}}, 0.5}, DecodeMmdRequest);
  ExpectRoundTrip(MmdRequest{{{0}, {1}}, {{2}, {3}}, std::nullopt}, DecodeMmdRequest);
  ExpectRoundTrip(RadiusRequest{34, 0.05, 1, std::nullopt}, DecodeRadiusRequest);
  ExpectRoundTrip(RadiusRequest{10, 0.1, 2, ShiftSpec{{{0}, {1}}, {{0.5}, {1.5}}, 0.3}},
                  DecodeRadiusRequest);
  ExpectRoundTrip(RadiusRequest{10, 0.1, 2, ShiftSpec{{{0}, {1}}, {{0.5}, {1.5}}, std::nullopt}},
                  DecodeRadiusRequest);
  ExpectRoundTrip(BootstrapRadius(0.5, 7), DecodeRadiusRequest);
  ExpectRoundTrip(BootstrapRadius(std::nullopt, 18446744073709551615ull), DecodeRadiusRequest);  // the largest seed
  RadiusRequest shifted = BootstrapRadius(std::nullopt, 1);
  shifted.shift = ShiftSpec{{{0, 0}, {1, 1}}, {{0.5, 0}, {1.5, 1}}, 0.3};
  ExpectRoundTrip(shifted, DecodeRadiusRequest);
}

TEST(JsonCodecRoundTrip, Responses) {
  TightenPoint plain{{1, 2}, -0.5, 0.1, -0.4, true, 1, {0.3, -0.3}, std::nullopt, std::nullopt};
  TightenPoint certified = plain;
  certified.certificate = Certificate();
  certified.status = "time_limit";
  ExpectRoundTrip(TightenResponse{KernelMethod(true), 0.2, 34, std::nullopt, {plain, certified}},
                  DecodeTightenResponse);
  ExpectRoundTrip(TightenResponse{Method("gradient"), 0.2, 3, LinearTightening{{1, -2.5}, 2.25, "optimal"},
                                  {plain}},
                  DecodeTightenResponse);
  ExpectRoundTrip(TightenResponse{Method("scenario"), 0, 1, std::nullopt, {}},
                  DecodeTightenResponse);
  ExpectRoundTrip(SolveResponse{"optimal", {1, 2}, 276.558784802708, {{-1, 1, true}, {0.5, -0.5, false}},
                                17, 15.1, "sqp", 3.25e-9},
                  DecodeSolveResponse);
  ExpectRoundTrip(SolveResponse{"infeasible", {}, 0, {}, 0, 0, "ipopt", 0.5}, DecodeSolveResponse);
  ExpectRoundTrip(ScenarioCountResponse{34.5437, 35, 22}, DecodeScenarioCountResponse);
  ExpectRoundTrip(MmdResponse{-0.01, 0, 0.8}, DecodeMmdResponse);
  ExpectRoundTrip(RadiusResponse{0.6, 0.5, 0.1}, DecodeRadiusResponse);
  ExpectRoundTrip(BootstrapAnswer(), DecodeRadiusResponse);
}

// ---- encoder shape -----------------------------------------------------------

TEST(JsonCodecEncode, OptionalPartsAreOmittedWhenAbsent) {
  EXPECT_EQ(Encode(Linear(false)), Parse(R"({"type":"linear","a":[1,-2.5],"b":3})"));
  EXPECT_EQ(Encode(Method("gradient")), Parse(R"({"name":"gradient","epsilon":0.2})"));
  EXPECT_EQ(Encode(KernelMethod(false)),
            Parse(R"({"name":"kernel","epsilon":0.2,"grid":{"points_per_dim":7,"margin":1.0}})"));
  json response = Encode(TightenResponse{Method("gradient"), 0.2, 3, std::nullopt,
                                         {TightenPoint{{1}, 0, 0, 0, true, 0, {1}, std::nullopt, std::nullopt}}});
  EXPECT_FALSE(response.contains("linear"));
  EXPECT_FALSE(response["points"][0].contains("certificate"));
  json plain_constraint = Encode(SolveRequest{VariablesSpec{1, {}, {}, {}}, ObjectiveSpec{"x1", {}},
                                              {ProgramConstraintSpec{Linear(false), {}, {}, {}, false}},
                                              {}})["constraints"][0];
  EXPECT_EQ(plain_constraint, json::object({{"constraint", Encode(Linear(false))}}));
  // Lemma 1 is written as before the bootstrap (no "method"), and each
  // method writes only the fields it reads.
  EXPECT_EQ(Encode(RadiusRequest{34, 0.05, 1, std::nullopt}), Parse(R"({"n":34,"alpha":0.05,"kernel_bound":1.0})"));
  EXPECT_EQ(Encode(BootstrapRadius(std::nullopt, 7)),
            Parse(R"({"method":"bootstrap","n":3,"alpha":0.15,"samples":[[0,0],[1,0.5],[-0.25,2]],
                      "resamples":500,"seed":7})"));
  // Answers always name the method; only the bootstrap's carry B and sigma.
  EXPECT_EQ(Encode(RadiusResponse{0.6, 0.5, 0.1}),
            Parse(R"({"epsilon":0.6,"concentration":0.5,"shift_mmd":0.1,"method":"lemma1"})"));
  EXPECT_EQ(Encode(BootstrapAnswer()),
            Parse(R"({"epsilon":0.45,"concentration":0.35,"shift_mmd":0.1,"method":"bootstrap",
                      "resamples":200,"bandwidth":0.8})"));
}

TEST(JsonCodecEncode, NonFiniteResponseNumbersTravelAsNull) {
  double nan = std::numeric_limits<double>::quiet_NaN();
  SolveResponse diverged{"numerical_error", {nan, 1}, nan, {}, 3, 1};
  std::string text = Encode(diverged).dump();
  EXPECT_THAT(text, HasSubstr(R"("objective":null)"));
  StatusOr<SolveResponse> decoded = DecodeSolveResponse(Parse(text));
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_TRUE(std::isnan(decoded->objective));
  EXPECT_TRUE(std::isnan(decoded->x[0]));
  EXPECT_EQ(decoded->x[1], 1);
}

TEST(JsonCodecEncode, RequireFiniteNumbersNamesTheFirstNonFiniteNumber) {
  double nan = std::numeric_limits<double>::quiet_NaN();
  TightenPoint point{{1, 2}, -0.5, 0.1, -0.4, true, 1, {0.3, -0.3}, std::nullopt, std::nullopt};
  TightenResponse response{Method("gradient"), 0.2, 3, LinearTightening{{1, -2.5}, 2.25, std::nullopt}, {point, point}};
  EXPECT_TRUE(RequireFiniteNumbers(Encode(response)).ok());
  response.points[1].robust_value = nan;
  Status status = RequireFiniteNumbers(Encode(response));
  EXPECT_EQ(status.code(), StatusCode::kInternal);
  EXPECT_THAT(status.message(), HasSubstr("/points/1/robust_value"));
  response.points[1].robust_value = 0;
  response.linear->b_tightened = std::numeric_limits<double>::infinity();
  EXPECT_THAT(RequireFiniteNumbers(Encode(response)).message(), HasSubstr("/linear/b_tightened"));
  EXPECT_THAT(RequireFiniteNumbers(Encode(RadiusResponse{nan, 0.5, 0})).message(), HasSubstr("/epsilon"));
  // The contract's nullable numbers are explicit nulls and pass.
  SolveResponse diverged{"numerical_error", {nan, 1}, nan, {{nan, nan, false}}, 3, 1};
  json encoded = Encode(diverged);
  EXPECT_TRUE(encoded["objective"].is_null());
  EXPECT_TRUE(encoded["x"][0].is_null());
  EXPECT_TRUE(encoded["constraints"][0]["robust_value"].is_null());
  EXPECT_TRUE(RequireFiniteNumbers(encoded).ok());
  // ... but not a non-finite solve time.
  diverged.solve_time_ms = nan;
  EXPECT_THAT(RequireFiniteNumbers(Encode(diverged)).message(), HasSubstr("/solve_time_ms"));
}

// ---- decoder details -------------------------------------------------------

TEST(JsonCodecDecode, WholeNumbersAndDefaults) {
  StatusOr<ScenarioCountRequest> count =
      DecodeScenarioCountRequest(Parse(R"({"level":0.85,"beta":0.15,"dimension":2.0})"));
  ASSERT_TRUE(count.ok()) << count.status().ToString();
  EXPECT_EQ(count->dimension, 2);  // 2.0 is an integer

  StatusOr<RadiusRequest> radius = DecodeRadiusRequest(Parse(R"({"n":34,"alpha":0.05})"));
  ASSERT_TRUE(radius.ok()) << radius.status().ToString();
  EXPECT_EQ(radius->kernel_bound, 1);
  EXPECT_FALSE(radius->shift.has_value());
  EXPECT_EQ(radius->method, "lemma1");
  radius = DecodeRadiusRequest(Parse(R"({"method":"lemma1","n":34,"alpha":0.05})"));
  ASSERT_TRUE(radius.ok()) << radius.status().ToString();
  EXPECT_EQ(radius->n, 34);

  // The bootstrap's n is the row count; B = 200, seed 1, no bandwidth.
  radius = DecodeRadiusRequest(Parse(R"({"method":"bootstrap","alpha":0.15,"samples":[[0],[1],[3]]})"));
  ASSERT_TRUE(radius.ok()) << radius.status().ToString();
  EXPECT_EQ(radius->method, "bootstrap");
  EXPECT_EQ(radius->n, 3);
  EXPECT_EQ(radius->samples, Matrix({{0}, {1}, {3}}));
  EXPECT_EQ(radius->resamples, 200);
  EXPECT_EQ(radius->seed, 1u);
  EXPECT_FALSE(radius->bandwidth.has_value());
  radius = DecodeRadiusRequest(Parse(R"({"method":"bootstrap","n":3.0,"alpha":0.15,"samples":[[0],[1],[3]]})"));
  ASSERT_TRUE(radius.ok()) << radius.status().ToString();  // the matching n is accepted

  // An answer of a drcd from before the bootstrap has no "method": Lemma 1.
  StatusOr<RadiusResponse> answer = DecodeRadiusResponse(Parse(R"({"epsilon":1,"concentration":1,"shift_mmd":0})"));
  ASSERT_TRUE(answer.ok()) << answer.status().ToString();
  EXPECT_EQ(answer->method, "lemma1");

  StatusOr<SolveRequest> solve = DecodeSolveRequest(Parse(
      R"({"variables":{"dimension":2},"objective":{"quadratic":{"H":[[1,0],[0,1]]}},
          "constraints":[{"constraint":{"type":"expression","expr":"x1-xi1"},"scenarios":[[1]]}]})"));
  ASSERT_TRUE(solve.ok()) << solve.status().ToString();
  EXPECT_EQ(solve->objective.quadratic->c, Vector({0, 0}));  // absent c is zero
  EXPECT_EQ(solve->constraints[0].method.name, "scenario");
  EXPECT_EQ(solve->options.max_iterations, 3000);
  EXPECT_EQ(solve->options.solver, "auto");
  EXPECT_EQ(solve->options.real_time_iterations, 0);

  StatusOr<MethodSpec> scenario = DecodeMethod(Parse(R"({"name":"scenario"})"), "/method");
  ASSERT_TRUE(scenario.ok());
  EXPECT_EQ(scenario->epsilon, 0);  // not required for scenario
}

TEST(JsonCodecDecode, EmbeddedDecodersReportFromTheirRoot) {
  StatusOr<ConstraintSpec> constraint =
      DecodeConstraint(Parse(R"({"type":"linear","b":1})"), "/state_constraints/1");
  ASSERT_FALSE(constraint.ok());
  EXPECT_EQ(constraint.status().field(), "/state_constraints/1/a");
  EXPECT_EQ(constraint.status().message(), "is required");

  StatusOr<MethodSpec> method =
      DecodeMethod(Parse(R"({"name":"gradient","epsilonn":0.2})"), "/method");
  ASSERT_FALSE(method.ok());
  EXPECT_EQ(method.status().field(), "/method/epsilonn");
  EXPECT_EQ(method.status().message(), "unknown field");
  EXPECT_EQ(method.status().code(), StatusCode::kInvalidArgument);
}

TEST(JsonCodecDecode, NonFiniteValuesBuiltInMemoryAreRejected) {
  json request = Parse(R"({"level":0.85,"beta":0.15,"dimension":2})");
  request["level"] = std::numeric_limits<double>::infinity();
  Status status = DecodeScenarioCountRequest(request).status();
  EXPECT_EQ(status.field(), "/level");
  EXPECT_EQ(status.message(), "must be a finite number");

  json mmd = Parse(R"({"x":[[0],[1]],"y":[[2],[3]]})");
  mmd["y"][1][0] = std::numeric_limits<double>::quiet_NaN();
  status = DecodeMmdRequest(mmd).status();
  EXPECT_EQ(status.field(), "/y/1/0");
  EXPECT_EQ(status.message(), "must be a finite number");
}

// ---- the table of bad inputs -------------------------------------------------

constexpr const char* kTighten =
    R"({"constraint":{"type":"linear","a":[1,2],"b":3},"scenarios":[[0.1,0.2],[0.3,0.4]],
        "method":{"name":"gradient","epsilon":0.2},"points":[[1,2]]})";
constexpr const char* kSolve =
    R"({"variables":{"dimension":2,"lower":[-1,-1],"upper":[1,1]},
        "objective":{"quadratic":{"H":[[2,0],[0,2]],"c":[1,1]}},
        "constraints":[{"constraint":{"type":"expression","expr":"x1+x2+xi1"},"scenarios":[[0.1],[0.2]],
                        "method":{"name":"gradient","epsilon":0.1}},
                       {"constraint":{"type":"linear","a":[1,-1],"b":0},"equality":true}],
        "options":{"tolerance":1e-8}})";
constexpr const char* kCount = R"({"level":0.85,"beta":0.15,"dimension":2})";
constexpr const char* kMmd = R"({"x":[[0,0],[1,1]],"y":[[0,1],[1,0],[2,2]],"bandwidth":0.5})";
constexpr const char* kRadius =
    R"({"n":34,"alpha":0.05,"kernel_bound":1,"shift":{"train":[[0],[1]],"test":[[0.5],[1.5]],"bandwidth":0.5}})";
constexpr const char* kBootstrapRadius =
    R"({"method":"bootstrap","n":3,"alpha":0.15,"samples":[[0,0],[1,0],[0,1]],"resamples":100,"bandwidth":0.5,
        "seed":7,"shift":{"train":[[0],[1]],"test":[[0.5],[1.5]]}})";
constexpr const char* kBootstrapRadiusResponse =
    R"({"epsilon":0.45,"concentration":0.35,"shift_mmd":0.1,"method":"bootstrap","resamples":200,"bandwidth":0.8})";
constexpr const char* kSolveResponse =
    R"({"status":"optimal","x":[1,2],"objective":3,"constraints":[{"robust_value":-1,"slack":1,"satisfied":true}],
        "iterations":10,"solve_time_ms":1.5,"solver":"ipopt","kkt_residual":4e-9})";
constexpr const char* kTightenResponse =
    R"({"method":{"name":"kernel","epsilon":0.1,"grid":{"points_per_dim":7,"margin":1}},"epsilon":0.1,
        "scenario_count":2,"points":[{"x":[1],"scenario_value":0,"regularizer":0.1,"robust_value":0.1,
        "satisfied":false,"argmax_scenario":0,"gradient":[1],"certificate":{"f0":0,"alpha":[1,2],
        "bandwidth":0.5,"support_points":[[0],[1]],"rkhs_norm":1}}]})";

const Decoder kTightenDecoder = StatusOf<DecodeTightenRequest>;
const Decoder kSolveDecoder = StatusOf<DecodeSolveRequest>;
const Decoder kCountDecoder = StatusOf<DecodeScenarioCountRequest>;
const Decoder kMmdDecoder = StatusOf<DecodeMmdRequest>;
const Decoder kRadiusDecoder = StatusOf<DecodeRadiusRequest>;
const Decoder kRadiusResponseDecoder = StatusOf<DecodeRadiusResponse>;
const Decoder kSolveResponseDecoder = StatusOf<DecodeSolveResponse>;
const Decoder kTightenResponseDecoder = StatusOf<DecodeTightenResponse>;

const BadInput kBadInputs[] = {
    // tighten: constraint
    {kTightenDecoder, kTighten, "/constraint/a", kRemove, "/constraint/a", "is required"},
    {kTightenDecoder, kTighten, "/constraint/a", "[]", "/constraint/a", "must not be empty"},
    {kTightenDecoder, kTighten, "/constraint/b", R"("3")", "/constraint/b", "must be a number"},
    {kTightenDecoder, kTighten, "/constraint/b", "null", "/constraint/b", "must be a number"},
    {kTightenDecoder, kTighten, "/constraint/c", "1", "/constraint/c", "unknown field"},
    {kTightenDecoder, kTighten, "/constraint", "[]", "/constraint", "must be an object"},
    {kTightenDecoder, kTighten, "/constraint/type", kRemove, "/constraint/type", "is required"},
    {kTightenDecoder, kTighten, "/constraint/type", R"("quadratic")", "/constraint/type",
     "must be one of linear, expression, svm, mlp"},
    {kTightenDecoder, kTighten, "/constraint/type", R"("expression")", "/constraint/a",
     "unknown field"},
    {kTightenDecoder, kTighten, "/constraint", R"({"type":"expression","expr":""})",
     "/constraint/expr", "must not be empty"},
    {kTightenDecoder, kTighten, "/constraint", R"({"type":"expression","expr":3})",
     "/constraint/expr", "must be a string"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"svm","support_vectors":[[0,0],[1,1]],"coefficients":[1],"gamma":0.5})",
     "/constraint/coefficients", "has 1 entries but support_vectors has 2 rows"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"svm","support_vectors":[[0,0]],"coefficients":[1],"gamma":0})",
     "/constraint/gamma", "must be > 0"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"svm","support_vectors":[[0,0]],"coefficients":[1]})", "/constraint/gamma",
     "is required"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"mlp","layers":[{"weights":[[1,2],[3,4]],"bias":[0]}]})",
     "/constraint/layers/0/bias", "has 1 entries but weights has 2 rows"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"mlp","layers":[{"weights":[[1,2],[3,4]],"bias":[0,0],"activation":"tanh"},
                                {"weights":[[1,2,3]],"bias":[0]}]})",
     "/constraint/layers/1/weights", "has rows of 3 entries but layer 0 has 2 outputs"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"mlp","layers":[{"weights":[[1,2],[3,4]],"bias":[0,0]}]})",
     "/constraint/layers/0/weights", "has 2 rows but the last layer must have 1 output"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"mlp","layers":[{"weights":[[1]],"bias":[0],"activation":"swish"}]})",
     "/constraint/layers/0/activation", "must be one of tanh, relu, softplus, sigmoid, identity"},
    {kTightenDecoder, kTighten, "/constraint",
     R"({"type":"mlp","layers":[{"weight":[[1]],"bias":[0]}]})", "/constraint/layers/0/weight",
     "unknown field"},
    {kTightenDecoder, kTighten, "/constraint", R"({"type":"mlp","layers":[]})",
     "/constraint/layers", "must not be empty"},
    // tighten: method
    {kTightenDecoder, kTighten, "/method/epsilonn", "0.3", "/method/epsilonn", "unknown field"},
    {kTightenDecoder, kTighten, "/method/epsilon", kRemove, "/method/epsilon", "is required"},
    {kTightenDecoder, kTighten, "/method/epsilon", "-1", "/method/epsilon", "must be in [0, 1e+150]"},
    // parameters whose answer would not be finite
    {kTightenDecoder, kTighten, "/method/epsilon", "1e308", "/method/epsilon", "must be in [0, 1e+150]"},
    {kTightenDecoder, kTighten, "/method", R"({"name":"kernel","epsilon":1e308})", "/method/epsilon",
     "must be in [0, 100]"},
    {kTightenDecoder, kTighten, "/method", R"({"name":"kernel","epsilon":0.1,"bandwidth":1e-300})",
     "/method/bandwidth", "must be in [1e-150, 1e+150]"},
    {kTightenDecoder, kTighten, "/method", R"({"name":"kernel","epsilon":0.1,"grid":{"margin":1e300}})",
     "/method/grid/margin", "must be in [0, 1e+150]"},
    {kTightenDecoder, kTighten, "/constraint/a", "[1e300, 1]", "/constraint/a/0", "must be in [-1e+150, 1e+150]"},
    {kTightenDecoder, kTighten, "/constraint/g", "[1, -1e151]", "/constraint/g/1", "must be in [-1e+150, 1e+150]"},
    {kTightenDecoder, kTighten, "/method/name", R"("foo")", "/method/name",
     "must be one of scenario, gradient, kernel, rkhs_norm"},
    {kTightenDecoder, kTighten, "/method", R"({"epsilon":0.1})", "/method/name", "is required"},
    {kTightenDecoder, kTighten, "/method", R"("gradient")", "/method", "must be an object"},
    {kTightenDecoder, kTighten, "/method", kRemove, "/method", "is required"},
    {kTightenDecoder, kTighten, "/method/bandwidth", "0.5", "/method/bandwidth",
     "only allowed with name kernel"},
    {kTightenDecoder, kTighten, "/method", R"({"name":"kernel","epsilon":0.1,"bandwidth":0})",
     "/method/bandwidth", "must be in [1e-150, 1e+150]"},
    {kTightenDecoder, kTighten, "/method",
     R"({"name":"kernel","epsilon":0.1,"grid":{"points_per_dim":2.5}})",
     "/method/grid/points_per_dim", "must be an integer"},
    {kTightenDecoder, kTighten, "/method", R"({"name":"kernel","epsilon":0.1,"grid":{"points_per_dim":0}})",
     "/method/grid/points_per_dim", "must be between 2 and 64"},
    {kTightenDecoder, kTighten, "/method",
     R"({"name":"kernel","epsilon":0.1,"grid":{"points":3}})", "/method/grid/points",
     "unknown field"},
    // tighten: matrices and the root
    {kTightenDecoder, kTighten, "/scenarios", "[[1,2],[3,4],[5,6,7]]", "/scenarios/2",
     "has 3 entries but row 0 has 2"},
    {kTightenDecoder, kTighten, "/scenarios", R"([[1,2],[3,4],[5,6],[7,"x"]])", "/scenarios/3/1",
     "must be a number"},
    {kTightenDecoder, kTighten, "/scenarios/0/0", "true", "/scenarios/0/0", "must be a number"},
    {kTightenDecoder, kTighten, "/scenarios", "[]", "/scenarios", "must not be empty"},
    {kTightenDecoder, kTighten, "/scenarios", "[[]]", "/scenarios/0", "must not be empty"},
    {kTightenDecoder, kTighten, "/scenarios", "[1,2]", "/scenarios/0", "must be an array"},
    {kTightenDecoder, kTighten, "/scenarios", "{}", "/scenarios", "must be an array"},
    {kTightenDecoder, kTighten, "/points", "[[1,2],[3]]", "/points/1",
     "has 1 entries but row 0 has 2"},
    {kTightenDecoder, kTighten, "/extra", "1", "/extra", "unknown field"},
    {kTightenDecoder, kTighten, "/a~1b~0c", "1", "/a~1b~0c", "unknown field"},
    {kTightenDecoder, kTighten, "", "[1]", "", "must be an object"},
    // solve
    {kSolveDecoder, kSolve, "/variables", kRemove, "/variables", "is required"},
    {kSolveDecoder, kSolve, "/variables/dimension", "1.5", "/variables/dimension",
     "must be an integer"},
    {kSolveDecoder, kSolve, "/variables/dimension", "0", "/variables/dimension", "must be >= 1"},
    {kSolveDecoder, kSolve, "/variables/dimension", "3000000000", "/variables/dimension",
     "must be between 1 and 2147483647"},
    {kSolveDecoder, kSolve, "/variables/lower", "[0]", "/variables/lower",
     "has 1 entries but dimension is 2"},
    {kSolveDecoder, kSolve, "/variables/lower", "[0,2]", "/variables/lower/1", "exceeds upper/1"},
    {kSolveDecoder, kSolve, "/objective/expr", R"("x1")", "/objective",
     "must have exactly one of expr, quadratic"},
    {kSolveDecoder, kSolve, "/objective", "{}", "/objective",
     "must have exactly one of expr, quadratic"},
    {kSolveDecoder, kSolve, "/objective", R"({"expr":""})", "/objective/expr",
     "must not be empty"},
    {kSolveDecoder, kSolve, "/objective/quadratic/H", "[[1,2,3],[4,5,6]]",
     "/objective/quadratic/H", "must be square, is 2 x 3"},
    {kSolveDecoder, kSolve, "/objective/quadratic/c", "[1]", "/objective/quadratic/c",
     "has 1 entries but H has 2 rows"},
    {kSolveDecoder, kSolve, "/constraints", "{}", "/constraints", "must be an array"},
    {kSolveDecoder, kSolve, "/constraints/0/scenarios", "[]", "/constraints/0/scenarios",
     "must not be empty"},
    {kSolveDecoder, kSolve, "/constraints/0/variables", "[0,-1]", "/constraints/0/variables/1",
     "must be >= 0"},
    {kSolveDecoder, kSolve, "/constraints/0/variables", R"([0,"a"])",
     "/constraints/0/variables/1", "must be an integer"},
    {kSolveDecoder, kSolve, "/constraints/0/equality", "true", "/constraints/0/equality",
     "only allowed without scenarios"},
    {kSolveDecoder, kSolve, "/constraints/0/method/epsilonn", "1",
     "/constraints/0/method/epsilonn", "unknown field"},
    {kSolveDecoder, kSolve, "/constraints/1/method", R"({"name":"scenario"})",
     "/constraints/1/method", "only allowed with scenarios"},
    {kSolveDecoder, kSolve, "/constraints/1/equality", R"("yes")", "/constraints/1/equality",
     "must be a boolean"},
    {kSolveDecoder, kSolve, "/constraints/1/constraint/a/1", R"("x")",
     "/constraints/1/constraint/a/1", "must be a number"},
    {kSolveDecoder, kSolve, "/options/tol", "1", "/options/tol", "unknown field"},
    {kSolveDecoder, kSolve, "/options/max_iterations", "10.5", "/options/max_iterations",
     "must be an integer"},
    {kSolveDecoder, kSolve, "/options/print_level", "13", "/options/print_level",
     "must be between 0 and 12"},
    {kSolveDecoder, kSolve, "/options/time_limit_s", "0", "/options/time_limit_s", "must be > 0"},
    {kSolveDecoder, kSolve, "/options/solver", R"("osqp")", "/options/solver", "must be one of auto, sqp, ipopt"},
    {kSolveDecoder, kSolve, "/options/solver", "1", "/options/solver", "must be one of auto, sqp, ipopt"},
    {kSolveDecoder, kSolve, "/options/real_time_iterations", "101", "/options/real_time_iterations",
     "must be between 0 and 100"},
    {kSolveDecoder, kSolve, "/options/real_time_iterations", "-1", "/options/real_time_iterations",
     "must be between 0 and 100"},
    // statistics
    {kCountDecoder, kCount, "/level", "1", "/level", "must be in (0, 1)"},
    {kCountDecoder, kCount, "/beta", kRemove, "/beta", "is required"},
    {kCountDecoder, kCount, "/dimension", R"("2")", "/dimension", "must be an integer"},
    {kCountDecoder, kCount, "/dimension", "-3", "/dimension", "must be >= 1"},
    {kCountDecoder, kCount, "/confidence", "0.9", "/confidence", "unknown field"},
    {kMmdDecoder, kMmd, "/x", "[[0,0]]", "/x", "must have at least 2 rows"},
    {kMmdDecoder, kMmd, "/y", "[[0,1,2],[1,0,2]]", "/y/0", "has 3 entries but rows of x have 2"},
    {kMmdDecoder, kMmd, "/bandwidth", "-1", "/bandwidth", "must be > 0"},
    {kMmdDecoder, kMmd, "/y", kRemove, "/y", "is required"},
    {kRadiusDecoder, kRadius, "/n", "0", "/n", "must be >= 1"},
    {kRadiusDecoder, kRadius, "/alpha", kRemove, "/alpha", "is required"},
    {kRadiusDecoder, kRadius, "/alpha", "1.5", "/alpha", "must be in (0, 1)"},
    {kRadiusDecoder, kRadius, "/kernel_bound", "0", "/kernel_bound", "must be > 0"},
    {kRadiusDecoder, kRadius, "/shift/test", kRemove, "/shift/test", "is required"},
    {kRadiusDecoder, kRadius, "/shift/foo", "1", "/shift/foo", "unknown field"},
    {kRadiusDecoder, kRadius, "/shift/train/1", "[1,2]", "/shift/train/1",
     "has 2 entries but row 0 has 1"},
    {kRadiusDecoder, kRadius, "/method", R"("lemma2")", "/method", "must be one of lemma1, bootstrap"},
    {kRadiusDecoder, kRadius, "/samples", "[[0],[1]]", "/samples", "only allowed with method bootstrap"},
    {kRadiusDecoder, kRadius, "/resamples", "200", "/resamples", "only allowed with method bootstrap"},
    {kRadiusDecoder, kRadius, "/bandwidth", "0.5", "/bandwidth", "only allowed with method bootstrap"},
    {kRadiusDecoder, kRadius, "/seed", "1", "/seed", "only allowed with method bootstrap"},
    {kRadiusDecoder, kRadius, "/n", kRemove, "/n", "is required"},
    // the bootstrap radius
    {kRadiusDecoder, kBootstrapRadius, "/n", "4", "/n", "must equal the number of rows of samples (3)"},
    {kRadiusDecoder, kBootstrapRadius, "/n", "0", "/n", "must be >= 1"},
    {kRadiusDecoder, kBootstrapRadius, "/n", "2.5", "/n", "must be an integer"},
    {kRadiusDecoder, kBootstrapRadius, "/samples", kRemove, "/samples", "is required"},
    {kRadiusDecoder, kBootstrapRadius, "/samples", "[[0,0]]", "/samples", "must have at least 2 entries"},
    {kRadiusDecoder, kBootstrapRadius, "/samples/1", "[0]", "/samples/1", "has 1 entries but row 0 has 2"},
    {kRadiusDecoder, kBootstrapRadius, "/samples/0",
     "[0,1,2,3,4,5,6,7,8,9,0,1,2,3,4,5,6,7,8,9,0,1,2,3,4,5,6,7,8,9,0,1,2,3,4,5,6,7,8,9,0,1,2,3,4,5,6,7,8,9,"
     "0,1,2,3,4,5,6,7,8,9,0,1,2,3,4]",
     "/samples/0", "must have at most 64 entries"},
    {kRadiusDecoder, kBootstrapRadius, "/samples/2/1", R"("1")", "/samples/2/1", "must be a number"},
    {kRadiusDecoder, kBootstrapRadius, "/resamples", "0", "/resamples", "must be between 1 and 100000"},
    {kRadiusDecoder, kBootstrapRadius, "/resamples", "100001", "/resamples", "must be between 1 and 100000"},
    {kRadiusDecoder, kBootstrapRadius, "/resamples", "1.5", "/resamples", "must be an integer"},
    {kRadiusDecoder, kBootstrapRadius, "/alpha", kRemove, "/alpha", "is required"},
    {kRadiusDecoder, kBootstrapRadius, "/alpha", "0", "/alpha", "must be in (0, 1)"},
    {kRadiusDecoder, kBootstrapRadius, "/bandwidth", "0", "/bandwidth", "must be in [1e-150, 1e+150]"},
    {kRadiusDecoder, kBootstrapRadius, "/seed", "-1", "/seed", "must be >= 0"},
    {kRadiusDecoder, kBootstrapRadius, "/kernel_bound", "1", "/kernel_bound", "only allowed with method lemma1"},
    {kRadiusDecoder, kBootstrapRadius, "/shift/test", kRemove, "/shift/test", "is required"},
    {kRadiusDecoder, kBootstrapRadius, "/resample", "10", "/resample", "unknown field"},
    {kRadiusResponseDecoder, kBootstrapRadiusResponse, "/resamples", kRemove, "/resamples", "is required"},
    {kRadiusResponseDecoder, kBootstrapRadiusResponse, "/bandwidth", kRemove, "/bandwidth", "is required"},
    {kRadiusResponseDecoder, kBootstrapRadiusResponse, "/method", R"("lemma1")", "/resamples",
     "only allowed with method bootstrap"},
    {kRadiusResponseDecoder, kBootstrapRadiusResponse, "/method", R"("jackknife")", "/method",
     "must be one of lemma1, bootstrap"},
    // responses
    {kSolveResponseDecoder, kSolveResponse, "/status", R"("done")", "/status",
     "must be one of optimal, infeasible, iteration_limit, time_limit, numerical_error, cancelled"},
    {kSolveResponseDecoder, kSolveResponse, "/constraints/0/satisfied", kRemove,
     "/constraints/0/satisfied", "is required"},
    {kSolveResponseDecoder, kSolveResponse, "/constraints/0/slak", "1", "/constraints/0/slak",
     "unknown field"},
    {kSolveResponseDecoder, kSolveResponse, "/solver", R"("auto")", "/solver", "must be one of sqp, ipopt"},
    {kSolveResponseDecoder, kSolveResponse, "/kkt_residual", kRemove, "/kkt_residual", "is required"},
    {kTightenResponseDecoder, kTightenResponse, "/points/0/certificate/rkhs_norm", kRemove,
     "/points/0/certificate/rkhs_norm", "is required"},
    {kTightenResponseDecoder, kTightenResponse, "/points/0/argmax_scenario", "-1",
     "/points/0/argmax_scenario", "must be >= 0"},
    {kTightenResponseDecoder, kTightenResponse, "/points/0/x/0", R"("a")", "/points/0/x/0",
     "must be a number"},
    {kTightenResponseDecoder, kTightenResponse, "/linear", R"({"a":[1]})", "/linear/b_tightened",
     "is required"},
    {kTightenResponseDecoder, kTightenResponse, "/points/0/certificate/extra", "1",
     "/points/0/certificate/extra", "unknown field"},
};

TEST(JsonCodecBadInput, BaseDocumentsAreValid) {
  for (auto [decode, base] : {std::pair{kTightenDecoder, kTighten}, std::pair{kSolveDecoder, kSolve},
                              std::pair{kCountDecoder, kCount}, std::pair{kMmdDecoder, kMmd},
                              std::pair{kRadiusDecoder, kRadius}, std::pair{kRadiusDecoder, kBootstrapRadius},
                              std::pair{kRadiusResponseDecoder, kBootstrapRadiusResponse},
                              std::pair{kSolveResponseDecoder, kSolveResponse},
                              std::pair{kTightenResponseDecoder, kTightenResponse}}) {
    Status status = decode(Parse(base));
    EXPECT_TRUE(status.ok()) << status.ToString() << " in " << base;
  }
}

TEST(JsonCodecBadInput, EachEditFailsAtTheExpectedField) { ExpectEachEditFailsAtItsField(kBadInputs); }

TEST(JsonCodecBadInput, ResponsesAcceptNullNumbersButRequestsDoNot) {
  json response = Parse(kTightenResponse);
  response["points"][0]["robust_value"] = nullptr;
  StatusOr<TightenResponse> decoded = DecodeTightenResponse(response);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_TRUE(std::isnan(decoded->points[0].robust_value));
  json request = Parse(kCount);
  request["level"] = nullptr;
  EXPECT_EQ(DecodeScenarioCountRequest(request).status().message(), "must be a number");
}

// ---- ParseJson -------------------------------------------------------------

TEST(JsonCodecParse, MatchesNlohmannOnValidInput) {
  std::string text = std::string(kTighten) + "\n";
  EXPECT_EQ(Parse(text), json::parse(text));
  EXPECT_EQ(Parse(R"([{"a":[1,-2,3.5e-3,true,null,"x\u00e9"]},[],{},18446744073709551615])"),
            json::parse(R"([{"a":[1,-2,3.5e-3,true,null,"x\u00e9"]},[],{},18446744073709551615])"));
}

TEST(JsonCodecParse, TextToRequestEndToEnd) {
  StatusOr<json> parsed = ParseJson(R"({"x":[[0,0],[1,1]],"y":[[0,1],[1e999,0]]})");
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.status().field(), "/y/1/0");
  parsed = ParseJson(R"({"level":0.85,"beta":0.15,"dimension":2})");
  ASSERT_TRUE(parsed.ok());
  StatusOr<ScenarioCountRequest> request = DecodeScenarioCountRequest(*parsed);
  ASSERT_TRUE(request.ok());
  EXPECT_EQ(request->level, 0.85);
  EXPECT_EQ(request->beta, 0.15);
  EXPECT_EQ(request->dimension, 2);
}

}  // namespace
}  // namespace drc::api
