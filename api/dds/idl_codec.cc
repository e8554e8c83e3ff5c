#include "api/dds/idl_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>

#include <nlohmann/json.hpp>

#include "solvers/mpc/lti_system.h"

namespace drc::api::dds {
namespace {

static_assert(drc_MAX_STATE_DIMENSION == kMaxLtiDimension,
              "api/drc.idl bounds x, u and v by the largest state and input dimension of the model");

// A sequence longer than its api/drc.idl bound cannot be written (Cyclone's
// dds_write fails) nor received: refuse it first, naming the field.
Status CheckBound(size_t length, std::uint32_t bound, const std::string& field) {
  if (length <= bound) return Status();
  return Status(StatusCode::kInvalidArgument,
                "has " + std::to_string(length) + " numbers; over DDS at most " + std::to_string(bound) +
                    " (api/drc.idl; HTTP takes larger requests)",
                field);
}

// The C binding has no const: a view lends out our storage for dds_write,
// which only reads it.
char* Chars(const std::string& text) { return const_cast<char*>(text.c_str()); }

dds_sequence_double Sequence(const Vector& values) {
  dds_sequence_double sequence{};
  sequence._maximum = sequence._length = static_cast<std::uint32_t>(values.size());
  sequence._buffer = values.empty() ? nullptr : const_cast<double*>(values.data());
  sequence._release = false;
  return sequence;
}

Vector Copy(const dds_sequence_double& sequence) {
  if (sequence._buffer == nullptr) return {};
  return Vector(sequence._buffer, sequence._buffer + sequence._length);
}

std::string Copy(const char* text) { return text == nullptr ? std::string() : std::string(text); }

Status CheckFinite(const Vector& values, const std::string& field) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return Status::Invalid(field + "/" + std::to_string(i), "must be a finite number");
  }
  return Status();
}

// Rows of `columns` from a row-major sequence; fails at `field` when the
// length is not a multiple of columns or the sequence is empty.
StatusOr<Matrix> Rows(const Vector& values, std::uint32_t columns, const std::string& field,
                      const std::string& dimension_field) {
  if (columns == 0) return Status::Invalid(dimension_field, "must be at least 1");
  if (values.empty()) return Status::Invalid(field, "must not be empty");
  if (values.size() % columns != 0) {
    return Status::Invalid(field, "has " + std::to_string(values.size()) + " numbers, not a multiple of " +
                                      dimension_field.substr(1) + " = " + std::to_string(columns));
  }
  DRC_RETURN_IF_ERROR(CheckFinite(values, field));
  Matrix rows(values.size() / columns);
  for (size_t r = 0; r < rows.size(); ++r) {
    rows[r].assign(values.begin() + static_cast<std::ptrdiff_t>(r * columns),
                   values.begin() + static_cast<std::ptrdiff_t>((r + 1) * columns));
  }
  return rows;
}

// The worker receives the request as JSON text, which only carries UTF-8:
// JobRunner::Run's dump() would throw and the reply would say "internal".
bool IsUtf8(const std::string& text) {
  try {
    (void)nlohmann::json(text).dump();
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

Vector Flatten(const Matrix& rows) {
  Vector flat;
  for (const Vector& row : rows) flat.insert(flat.end(), row.begin(), row.end());
  return flat;
}

}  // namespace

drc_StateMeasurement StateMeasurementValues::View() const {
  drc_StateMeasurement sample{};
  sample.controller_id = Chars(controller_id);
  sample.seq = seq;
  sample.x = Sequence(x);
  return sample;
}

drc_ControlAction ControlActionValues::View() const {
  drc_ControlAction sample{};
  sample.controller_id = Chars(controller_id);
  sample.seq = seq;
  sample.u = Sequence(u);
  sample.status = Chars(status);
  sample.solve_time_ms = solve_time_ms;
  sample.error_message = Chars(error_message);
  sample.error_field = Chars(error_field);
  sample.step = step;
  sample.v = Sequence(v);
  sample.fallback = fallback;
  sample.iterations = iterations;
  sample.solver = Chars(solver);
  sample.kkt_residual = kkt_residual;
  sample.scenario_source = Chars(scenario_source);
  sample.adaptation_radius = Sequence(adaptation_radius);
  sample.adaptation_shift = adaptation_shift;
  sample.adaptation_window = adaptation_window;
  return sample;
}

drc_TightenRequest TightenRequestValues::View() const {
  drc_TightenRequest sample{};
  sample.client_id = Chars(client_id);
  sample.request_id = request_id;
  sample.constraint_kind = Chars(constraint_kind);
  sample.expression = Chars(expression);
  sample.linear_a = Sequence(linear_a);
  sample.linear_g = Sequence(linear_g);
  sample.linear_b = linear_b;
  sample.state_dimension = state_dimension;
  sample.uncertainty_dimension = uncertainty_dimension;
  sample.scenarios = Sequence(scenarios);
  sample.method = Chars(method);
  sample.epsilon = epsilon;
  sample.kernel_bandwidth = kernel_bandwidth;
  sample.grid_points_per_dim = grid_points_per_dim;
  sample.grid_margin = grid_margin;
  sample.points = Sequence(points);
  return sample;
}

drc_TightenReply TightenReplyValues::View() {
  bool_storage_ = std::make_unique<bool[]>(satisfied.size() + 1);
  for (size_t i = 0; i < satisfied.size(); ++i) bool_storage_[i] = satisfied[i];
  drc_TightenReply sample{};
  sample.client_id = Chars(client_id);
  sample.request_id = request_id;
  sample.status = Chars(status);
  sample.error_message = Chars(error_message);
  sample.error_field = Chars(error_field);
  sample.epsilon = epsilon;
  sample.scenario_count = scenario_count;
  sample.scenario_values = Sequence(scenario_values);
  sample.regularizers = Sequence(regularizers);
  sample.robust_values = Sequence(robust_values);
  sample.satisfied._maximum = sample.satisfied._length = static_cast<std::uint32_t>(satisfied.size());
  sample.satisfied._buffer = satisfied.empty() ? nullptr : bool_storage_.get();
  sample.satisfied._release = false;
  sample.has_linear = has_linear;
  sample.b_tightened = b_tightened;
  return sample;
}

std::string WireStatusName(const Status& status, bool about_controller) {
  if (about_controller && status.code() == StatusCode::kNotFound) return "unknown_controller";
  return StatusCodeName(status.code());
}

Status CheckSequenceBounds(const StateMeasurementValues& measurement) {
  if (measurement.controller_id.size() > kMaxControllerIdLength) {
    return Status::Invalid("/controller_id", "has " + std::to_string(measurement.controller_id.size()) +
                                                 " characters; at most " + std::to_string(kMaxControllerIdLength));
  }
  return CheckBound(measurement.x.size(), drc_MAX_STATE_DIMENSION, "/x");
}

StatusOr<StateMeasurementValues> DecodeStateMeasurement(const drc_StateMeasurement& sample) {
  // Checked before copying: a hostile sample's size must cost nothing more.
  if (sample.controller_id == nullptr || sample.controller_id[0] == '\0') {
    return Status::Invalid("/controller_id", "must not be empty");
  }
  if (std::strlen(sample.controller_id) > kMaxControllerIdLength) {
    return Status::Invalid("/controller_id", "has more than " + std::to_string(kMaxControllerIdLength) + " characters");
  }
  DRC_RETURN_IF_ERROR(CheckBound(sample.x._length, drc_MAX_STATE_DIMENSION, "/x"));
  StateMeasurementValues values;
  values.controller_id = Copy(sample.controller_id);
  values.seq = sample.seq;
  values.x = Copy(sample.x);
  if (values.x.empty()) return Status::Invalid("/x", "must not be empty");
  DRC_RETURN_IF_ERROR(CheckFinite(values.x, "/x"));
  return values;
}

StepRequest ToStepRequest(const StateMeasurementValues& measurement) { return StepRequest{measurement.x}; }

ControlActionValues EncodeControlAction(const std::string& controller_id, std::uint64_t seq,
                                        const StatusOr<StepResponse>& step) {
  ControlActionValues action;
  action.controller_id = controller_id;
  action.seq = seq;
  if (!step.ok()) {
    action.status = WireStatusName(step.status(), true);
    action.error_message = step.status().message();
    action.error_field = step.status().field();
    return action;
  }
  action.u = step->u;
  action.status = step->status;
  action.solve_time_ms = step->solve_time_ms;
  action.step = static_cast<std::uint64_t>(step->step);
  action.v = step->v;
  action.fallback = step->fallback;
  action.iterations = static_cast<std::uint32_t>(step->iterations);
  action.solver = step->solver;
  action.kkt_residual = step->kkt_residual;
  if (step->adaptation) {
    const AdaptationReportModel& report = *step->adaptation;
    action.scenario_source = report.scenario_source;
    // The IDL's bound (MAX_LINEAR_COEFFICIENTS); the HTTP answer has them all.
    action.adaptation_radius.assign(report.radius.begin(),
                                    report.radius.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(
                                                                report.radius.size(), kMaxSequenceRadius)));
    action.adaptation_shift = report.shift;
    action.adaptation_window = static_cast<std::uint32_t>(report.window);
  }
  return action;
}

ControlActionValues DecodeControlAction(const drc_ControlAction& sample) {
  ControlActionValues action;
  action.controller_id = Copy(sample.controller_id);
  action.seq = sample.seq;
  action.u = Copy(sample.u);
  action.status = Copy(sample.status);
  action.solve_time_ms = sample.solve_time_ms;
  action.error_message = Copy(sample.error_message);
  action.error_field = Copy(sample.error_field);
  action.step = sample.step;
  action.v = Copy(sample.v);
  action.fallback = sample.fallback;
  action.iterations = sample.iterations;
  action.solver = Copy(sample.solver);
  action.kkt_residual = sample.kkt_residual;
  action.scenario_source = Copy(sample.scenario_source);
  action.adaptation_radius = Copy(sample.adaptation_radius);
  action.adaptation_shift = sample.adaptation_shift;
  action.adaptation_window = sample.adaptation_window;
  return action;
}

StatusOr<TightenRequestValues> EncodeTightenRequest(const TightenRequest& request, const std::string& client_id,
                                                    std::uint64_t request_id) {
  TightenRequestValues values;
  values.client_id = client_id;
  values.request_id = request_id;
  if (const auto* linear = std::get_if<LinearSpec>(&request.constraint)) {
    values.constraint_kind = "linear";
    values.linear_a = linear->a;
    values.linear_g = linear->g;
    values.linear_b = linear->b;
  } else if (const auto* expression = std::get_if<ExpressionSpec>(&request.constraint)) {
    values.constraint_kind = "expression";
    values.expression = expression->expr;
  } else {
    return Status::Invalid("/constraint", "only linear and expression constraints travel over DDS; use HTTP");
  }
  values.state_dimension = request.points.empty() ? 0 : static_cast<std::uint32_t>(request.points[0].size());
  values.uncertainty_dimension = request.scenarios.empty() ? 0 : static_cast<std::uint32_t>(request.scenarios[0].size());
  values.scenarios = Flatten(request.scenarios);
  values.points = Flatten(request.points);
  DRC_RETURN_IF_ERROR(CheckTightenBounds(values));
  values.method = request.method.name;
  values.epsilon = request.method.epsilon;
  values.kernel_bandwidth = request.method.bandwidth.value_or(0);
  values.grid_points_per_dim = static_cast<std::uint32_t>(request.method.grid.points_per_dim);
  values.grid_margin = request.method.grid.margin;
  return values;
}

Status CheckTightenBounds(const TightenRequestValues& request) {
  DRC_RETURN_IF_ERROR(CheckBound(request.linear_a.size(), drc_MAX_LINEAR_COEFFICIENTS, "/linear_a"));
  DRC_RETURN_IF_ERROR(CheckBound(request.linear_g.size(), drc_MAX_LINEAR_COEFFICIENTS, "/linear_g"));
  DRC_RETURN_IF_ERROR(CheckBound(request.scenarios.size(), drc_MAX_SCENARIO_VALUES, "/scenarios"));
  return CheckBound(request.points.size(), drc_MAX_POINT_VALUES, "/points");
}

TightenRequestValues CopyTightenRequest(const drc_TightenRequest& sample) {
  TightenRequestValues values;
  values.client_id = Copy(sample.client_id);
  values.request_id = sample.request_id;
  values.constraint_kind = Copy(sample.constraint_kind);
  values.expression = Copy(sample.expression);
  values.linear_a = Copy(sample.linear_a);
  values.linear_g = Copy(sample.linear_g);
  values.linear_b = sample.linear_b;
  values.state_dimension = sample.state_dimension;
  values.uncertainty_dimension = sample.uncertainty_dimension;
  values.scenarios = Copy(sample.scenarios);
  values.method = Copy(sample.method);
  values.epsilon = sample.epsilon;
  values.kernel_bandwidth = sample.kernel_bandwidth;
  values.grid_points_per_dim = sample.grid_points_per_dim;
  values.grid_margin = sample.grid_margin;
  values.points = Copy(sample.points);
  return values;
}

StatusOr<TightenRequest> DecodeTightenRequest(const TightenRequestValues& values) {
  if (values.client_id.empty()) return Status::Invalid("/client_id", "must not be empty");
  DRC_RETURN_IF_ERROR(CheckTightenBounds(values));
  TightenRequest request;
  if (values.constraint_kind == "linear") {
    if (values.linear_a.size() != values.state_dimension) {
      return Status::Invalid("/linear_a", "has " + std::to_string(values.linear_a.size()) +
                                              " entries but state_dimension is " +
                                              std::to_string(values.state_dimension));
    }
    if (!values.linear_g.empty() && values.linear_g.size() != values.uncertainty_dimension) {
      return Status::Invalid("/linear_g", "has " + std::to_string(values.linear_g.size()) +
                                              " entries but uncertainty_dimension is " +
                                              std::to_string(values.uncertainty_dimension));
    }
    DRC_RETURN_IF_ERROR(CheckFinite(values.linear_a, "/linear_a"));
    DRC_RETURN_IF_ERROR(CheckFinite(values.linear_g, "/linear_g"));
    if (!std::isfinite(values.linear_b)) return Status::Invalid("/linear_b", "must be a finite number");
    request.constraint = LinearSpec{values.linear_a, values.linear_g, values.linear_b};
  } else if (values.constraint_kind == "expression") {
    if (values.expression.empty()) return Status::Invalid("/expression", "must not be empty");
    if (!IsUtf8(values.expression)) return Status::Invalid("/expression", "must be UTF-8 text");
    request.constraint = ExpressionSpec{values.expression};
  } else {
    return Status::Invalid("/constraint_kind", "must be \"linear\" or \"expression\", not \"" +
                                                   values.constraint_kind + "\"");
  }
  StatusOr<Matrix> scenarios = Rows(values.scenarios, values.uncertainty_dimension, "/scenarios", "/uncertainty_dimension");
  if (!scenarios.ok()) return scenarios.status();
  StatusOr<Matrix> points = Rows(values.points, values.state_dimension, "/points", "/state_dimension");
  if (!points.ok()) return points.status();
  request.scenarios = std::move(*scenarios);
  request.points = std::move(*points);
  if (!IsUtf8(values.method)) return Status::Invalid("/method", "must be UTF-8 text");
  request.method.name = values.method;
  if (!std::isfinite(values.epsilon)) return Status::Invalid("/epsilon", "must be a finite number");
  request.method.epsilon = values.epsilon;
  if (!std::isfinite(values.kernel_bandwidth)) return Status::Invalid("/kernel_bandwidth", "must be a finite number");
  if (values.kernel_bandwidth > 0) request.method.bandwidth = values.kernel_bandwidth;
  if (values.grid_points_per_dim != 0) request.method.grid.points_per_dim = static_cast<int>(values.grid_points_per_dim);
  if (!std::isfinite(values.grid_margin)) return Status::Invalid("/grid_margin", "must be a finite number");
  if (values.grid_margin >= 0) request.method.grid.margin = values.grid_margin;
  return request;
}

TightenReplyValues EncodeTightenReply(const std::string& client_id, std::uint64_t request_id,
                                      const StatusOr<TightenResponse>& response) {
  TightenReplyValues reply;
  reply.client_id = client_id;
  reply.request_id = request_id;
  if (!response.ok()) {
    reply.status = WireStatusName(response.status(), false);
    reply.error_message = response.status().message();
    reply.error_field = response.status().field();
    return reply;
  }
  reply.status = "ok";
  reply.epsilon = response->epsilon;
  reply.scenario_count = static_cast<std::uint32_t>(response->scenario_count);
  for (const TightenPoint& point : response->points) {
    reply.scenario_values.push_back(point.scenario_value);
    reply.regularizers.push_back(point.regularizer);
    reply.robust_values.push_back(point.robust_value);
    reply.satisfied.push_back(point.satisfied);
  }
  if (response->linear) {
    reply.has_linear = true;
    reply.b_tightened = response->linear->b_tightened;
  }
  return reply;
}

TightenReplyValues DecodeTightenReply(const drc_TightenReply& sample) {
  TightenReplyValues reply;
  reply.client_id = Copy(sample.client_id);
  reply.request_id = sample.request_id;
  reply.status = Copy(sample.status);
  reply.error_message = Copy(sample.error_message);
  reply.error_field = Copy(sample.error_field);
  reply.epsilon = sample.epsilon;
  reply.scenario_count = sample.scenario_count;
  reply.scenario_values = Copy(sample.scenario_values);
  reply.regularizers = Copy(sample.regularizers);
  reply.robust_values = Copy(sample.robust_values);
  if (sample.satisfied._buffer != nullptr) {
    reply.satisfied.assign(sample.satisfied._buffer, sample.satisfied._buffer + sample.satisfied._length);
  }
  reply.has_linear = sample.has_linear;
  reply.b_tightened = sample.b_tightened;
  return reply;
}

}  // namespace drc::api::dds
