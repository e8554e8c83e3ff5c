#include "api/dds/idl_codec.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::api::dds {
namespace {

using ::testing::ElementsAre;

TightenRequest LinearKernelRequest() {
  TightenRequest request;
  request.constraint = LinearSpec{{1.0, -2.0}, {}, 3.5};
  request.scenarios = {{0.1, 0.2}, {-0.3, 0.4}, {0.5, -0.6}};
  request.method.name = "kernel";
  request.method.epsilon = 0.25;
  request.method.bandwidth = 0.7;
  request.method.grid = GridSpec{5, 0.0};
  request.points = {{10, 2}, {1, -1}};
  return request;
}

void ExpectSameRequest(const TightenRequest& a, const TightenRequest& b) {
  ASSERT_EQ(a.constraint.index(), b.constraint.index());
  if (const auto* linear = std::get_if<LinearSpec>(&a.constraint)) {
    const auto& other = std::get<LinearSpec>(b.constraint);
    EXPECT_EQ(linear->a, other.a);
    EXPECT_EQ(linear->g, other.g);
    EXPECT_EQ(linear->b, other.b);
  } else {
    EXPECT_EQ(std::get<ExpressionSpec>(a.constraint).expr, std::get<ExpressionSpec>(b.constraint).expr);
  }
  EXPECT_EQ(a.scenarios, b.scenarios);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.method.name, b.method.name);
  EXPECT_EQ(a.method.epsilon, b.method.epsilon);
  EXPECT_EQ(a.method.bandwidth, b.method.bandwidth);
  EXPECT_EQ(a.method.grid.points_per_dim, b.method.grid.points_per_dim);
  EXPECT_EQ(a.method.grid.margin, b.method.grid.margin);
}

// Model -> IDL values -> C sample -> values -> model is the identity.
StatusOr<TightenRequest> RoundTrip(const TightenRequest& request) {
  StatusOr<TightenRequestValues> values = EncodeTightenRequest(request, "client-7", 42);
  if (!values.ok()) return values.status();
  const drc_TightenRequest sample = values->View();
  TightenRequestValues copied = CopyTightenRequest(sample);
  EXPECT_EQ(copied.client_id, "client-7");
  EXPECT_EQ(copied.request_id, 42u);
  return DecodeTightenRequest(copied);
}

TEST(IdlCodecTest, LinearTightenRequestRoundTrips) {
  const TightenRequest request = LinearKernelRequest();
  StatusOr<TightenRequest> back = RoundTrip(request);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameRequest(request, *back);
}

TEST(IdlCodecTest, ExpressionTightenRequestWithDefaultsRoundTrips) {
  TightenRequest request;
  request.constraint = ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"};
  request.scenarios = {{-0.039149, 0.022618}, {0.121232, -0.23717}};
  request.method.name = "gradient";
  request.method.epsilon = 0.1;
  request.points = {{10, 2}};
  StatusOr<TightenRequest> back = RoundTrip(request);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameRequest(request, *back);
  EXPECT_FALSE(back->method.bandwidth.has_value());
  EXPECT_EQ(back->method.grid.points_per_dim, 7);
  EXPECT_EQ(back->method.grid.margin, 1.0);
}

TEST(IdlCodecTest, SvmConstraintsStayOnHttp) {
  TightenRequest request = LinearKernelRequest();
  request.constraint = SvmSpec{};
  StatusOr<TightenRequestValues> values = EncodeTightenRequest(request, "c", 1);
  ASSERT_FALSE(values.ok());
  EXPECT_EQ(values.status().field(), "/constraint");
}

TEST(IdlCodecTest, BadTightenRequestsNameTheIdlField) {
  StatusOr<TightenRequestValues> encoded = EncodeTightenRequest(LinearKernelRequest(), "c", 1);
  ASSERT_TRUE(encoded.ok());
  auto field_of = [](TightenRequestValues values) { return DecodeTightenRequest(values).status().field(); };
  TightenRequestValues values = *encoded;
  values.scenarios.pop_back();  // 5 numbers, 2 columns
  EXPECT_EQ(field_of(values), "/scenarios");
  values = *encoded;
  values.points[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(values), "/points/3");
  values = *encoded;
  values.linear_a.push_back(1);
  EXPECT_EQ(field_of(values), "/linear_a");
  values = *encoded;
  values.constraint_kind = "quadratic";
  EXPECT_EQ(field_of(values), "/constraint_kind");
  values = *encoded;
  values.state_dimension = 0;
  EXPECT_EQ(field_of(values), "/linear_a");
  values = *encoded;
  values.uncertainty_dimension = 0;
  values.linear_g.clear();
  EXPECT_EQ(field_of(values), "/uncertainty_dimension");
  values = *encoded;
  values.client_id.clear();
  EXPECT_EQ(field_of(values), "/client_id");
  values = *encoded;
  values.method = "kern\xff";  // JSON (the worker's job) carries only UTF-8
  EXPECT_EQ(field_of(values), "/method");
  values = *encoded;
  values.constraint_kind = "expression";
  values.expression = "x1 + \xc3";
  EXPECT_EQ(field_of(values), "/expression");
}

TEST(IdlCodecTest, StateMeasurementRoundTripsAndRejectsNonFinite) {
  StateMeasurementValues measurement{"ctl", 9, {10.0, -0.5}};
  const drc_StateMeasurement sample = measurement.View();
  StatusOr<StateMeasurementValues> back = DecodeStateMeasurement(sample);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->controller_id, "ctl");
  EXPECT_EQ(back->seq, 9u);
  EXPECT_THAT(ToStepRequest(*back).x, ElementsAre(10.0, -0.5));

  measurement.x[1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(DecodeStateMeasurement(measurement.View()).status().field(), "/x/1");
  measurement.x.clear();
  EXPECT_EQ(DecodeStateMeasurement(measurement.View()).status().field(), "/x");
  measurement = StateMeasurementValues{"", 1, {1.0}};
  EXPECT_EQ(DecodeStateMeasurement(measurement.View()).status().field(), "/controller_id");
}

TEST(IdlCodecTest, MeasurementsOverTheIdlBoundsAreRefusedNamingTheField) {
  StateMeasurementValues measurement{"ctl", 1, Vector(drc_MAX_STATE_DIMENSION, 0.5)};
  EXPECT_TRUE(CheckSequenceBounds(measurement).ok());
  EXPECT_TRUE(DecodeStateMeasurement(measurement.View()).ok()) << "64 states are the model's limit, and allowed";
  measurement.x.push_back(0.5);
  EXPECT_EQ(CheckSequenceBounds(measurement).field(), "/x");
  EXPECT_EQ(CheckSequenceBounds(measurement).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeStateMeasurement(measurement.View()).status().field(), "/x");
  measurement = StateMeasurementValues{std::string(kMaxControllerIdLength, 'a'), 1, {1.0}};
  EXPECT_TRUE(DecodeStateMeasurement(measurement.View()).ok());
  measurement.controller_id.push_back('a');
  EXPECT_EQ(CheckSequenceBounds(measurement).field(), "/controller_id");
  EXPECT_EQ(DecodeStateMeasurement(measurement.View()).status().field(), "/controller_id");
}

TEST(IdlCodecTest, TighteningsOverTheIdlBoundsAreRefusedNamingTheField) {
  TightenRequest request = LinearKernelRequest();
  request.scenarios.assign(drc_MAX_SCENARIO_VALUES / 2, Vector{0.1, 0.2});
  StatusOr<TightenRequestValues> at_bound = EncodeTightenRequest(request, "c", 1);
  ASSERT_TRUE(at_bound.ok()) << at_bound.status().ToString();
  EXPECT_TRUE(DecodeTightenRequest(*at_bound).ok());
  request.scenarios.push_back({0.3, 0.4});
  EXPECT_EQ(EncodeTightenRequest(request, "c", 1).status().field(), "/scenarios");
  at_bound->scenarios.push_back(0.3);
  at_bound->scenarios.push_back(0.4);
  EXPECT_EQ(DecodeTightenRequest(*at_bound).status().field(), "/scenarios");

  request = LinearKernelRequest();
  request.points.assign(drc_MAX_POINT_VALUES / 2 + 1, Vector{1.0, 2.0});
  EXPECT_EQ(EncodeTightenRequest(request, "c", 1).status().field(), "/points");
  request = LinearKernelRequest();
  request.constraint = LinearSpec{Vector(drc_MAX_LINEAR_COEFFICIENTS + 1, 1.0), {}, 1.0};
  EXPECT_EQ(EncodeTightenRequest(request, "c", 1).status().field(), "/linear_a");
}

TEST(IdlCodecTest, ControlActionCarriesTheStepOrItsFailure) {
  StepResponse step;
  step.step = 3;
  step.u = {-1.5711};
  step.v = {-0.25};
  step.status = "optimal";
  step.solve_time_ms = 4.25;
  step.iterations = 11;
  step.fallback = false;
  step.solver = "sqp";
  step.kkt_residual = 3.5e-9;
  const ControlActionValues action = EncodeControlAction("ctl", 17, step);
  const ControlActionValues back = DecodeControlAction(action.View());
  EXPECT_EQ(back.controller_id, "ctl");
  EXPECT_EQ(back.seq, 17u);
  EXPECT_THAT(back.u, ElementsAre(-1.5711));
  EXPECT_THAT(back.v, ElementsAre(-0.25));
  EXPECT_EQ(back.status, "optimal");
  EXPECT_EQ(back.solve_time_ms, 4.25);
  EXPECT_EQ(back.step, 3u);
  EXPECT_EQ(back.iterations, 11u);
  EXPECT_FALSE(back.fallback);
  EXPECT_EQ(back.solver, "sqp");
  EXPECT_EQ(back.kkt_residual, 3.5e-9);
  EXPECT_TRUE(back.error_message.empty());
  EXPECT_TRUE(back.scenario_source.empty()) << "no adaptation, no source";
  EXPECT_TRUE(back.adaptation_radius.empty());

  step.adaptation = AdaptationReportModel{{0.3125, 0}, 0.125, 0.0625, "residuals", 17};
  const ControlActionValues adaptive = DecodeControlAction(EncodeControlAction("ctl", 18, step).View());
  EXPECT_EQ(adaptive.scenario_source, "residuals");
  EXPECT_THAT(adaptive.adaptation_radius, ElementsAre(0.3125, 0));
  EXPECT_EQ(adaptive.adaptation_shift, 0.125);
  EXPECT_EQ(adaptive.adaptation_window, 17u);

  const ControlActionValues unknown =
      DecodeControlAction(EncodeControlAction("nope", 1, Status(StatusCode::kNotFound, "no controller nope")).View());
  EXPECT_EQ(unknown.status, "unknown_controller");
  EXPECT_EQ(unknown.error_message, "no controller nope");
  EXPECT_TRUE(unknown.u.empty());
  EXPECT_TRUE(unknown.solver.empty());
  const ControlActionValues invalid =
      DecodeControlAction(EncodeControlAction("c", 2, Status::Invalid("/x", "has 3 entries, expected 2")).View());
  EXPECT_EQ(invalid.status, "invalid_argument");
  EXPECT_EQ(invalid.error_field, "/x");
}

TEST(IdlCodecTest, TightenReplyCarriesEveryPoint) {
  TightenResponse response;
  response.epsilon = 0.1;
  response.scenario_count = 10;
  response.linear = LinearTightening{{1, 0}, 2.662922, std::nullopt};
  TightenPoint first;
  first.scenario_value = -4.01;
  first.regularizer = 0.1;
  first.robust_value = -3.91;
  first.satisfied = true;
  TightenPoint second = first;
  second.robust_value = 0.5;
  second.satisfied = false;
  response.points = {first, second};
  TightenReplyValues reply = EncodeTightenReply("client", 5, response);
  const TightenReplyValues back = DecodeTightenReply(reply.View());
  EXPECT_EQ(back.status, "ok");
  EXPECT_EQ(back.request_id, 5u);
  EXPECT_EQ(back.scenario_count, 10u);
  EXPECT_THAT(back.robust_values, ElementsAre(-3.91, 0.5));
  EXPECT_THAT(back.scenario_values, ElementsAre(-4.01, -4.01));
  EXPECT_THAT(back.regularizers, ElementsAre(0.1, 0.1));
  EXPECT_THAT(back.satisfied, ElementsAre(true, false));
  EXPECT_TRUE(back.has_linear);
  EXPECT_EQ(back.b_tightened, 2.662922);

  TightenReplyValues failed = EncodeTightenReply("client", 6, Status::Invalid("/points", "must not be empty"));
  const TightenReplyValues failed_back = DecodeTightenReply(failed.View());
  EXPECT_EQ(failed_back.status, "invalid_argument");
  EXPECT_EQ(failed_back.error_field, "/points");
  EXPECT_TRUE(failed_back.robust_values.empty());
}

}  // namespace
}  // namespace drc::api::dds
