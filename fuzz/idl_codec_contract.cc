#include "fuzz/idl_codec_contract.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <exception>

#include "api/json_codec.h"
#include "fuzz/fuzz_bytes.h"

namespace drc::fuzz {
namespace {

using namespace api::dds;

enum class SampleKind : std::uint8_t { kStateMeasurement, kTightenRequest, kControlAction, kTightenReply };
constexpr int kSampleKinds = 4;

bool Same(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool Same(const api::Vector& a, const api::Vector& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (!Same(a[i], b[i])) return false;
  }
  return true;
}

// A string as a C sample can hold it: up to its first NUL.
std::string CString(std::string text) {
  text.resize(text.find('\0') == std::string::npos ? text.size() : text.find('\0'));
  return text;
}

bool AllFinite(const api::Vector& values) {
  for (double value : values) {
    if (!std::isfinite(value)) return false;
  }
  return true;
}

// A refusal must be invalid-argument at "/member" or "/member/index" of
// the IDL struct whose members are `members`.
Violation CheckRefusal(std::string_view what, const Status& status, std::initializer_list<std::string_view> members) {
  if (status.code() != StatusCode::kInvalidArgument && status.code() != StatusCode::kResourceExhausted) {
    return std::string(what) + " refused with " + status.ToString() + ", not invalid_argument";
  }
  const std::string& field = status.field();
  if (field.size() < 2 || field[0] != '/') return std::string(what) + " refused at '" + field + "', not a member";
  const std::string_view member = std::string_view(field).substr(1, field.find('/', 1) - 1);
  for (std::string_view name : members) {
    if (member == name) return std::nullopt;
  }
  return std::string(what) + " refused at '" + field + "', which is no member of the IDL struct";
}

std::string Encoded(const api::TightenRequest& request) { return api::Encode(request).dump(); }

StateMeasurementValues ReadMeasurement(ByteReader& reader) {
  StateMeasurementValues values;
  values.controller_id = CString(reader.String());
  values.seq = reader.U64();
  values.x = reader.Doubles();
  return values;
}

TightenRequestValues ReadTightenRequest(ByteReader& reader) {
  TightenRequestValues values;
  values.client_id = CString(reader.String());
  values.request_id = reader.U64();
  values.constraint_kind = CString(reader.String());
  values.expression = CString(reader.String());
  values.linear_a = reader.Doubles();
  values.linear_g = reader.Doubles();
  values.linear_b = reader.Double();
  values.state_dimension = reader.U32();
  values.uncertainty_dimension = reader.U32();
  values.scenarios = reader.Doubles();
  values.method = CString(reader.String());
  values.epsilon = reader.Double();
  values.kernel_bandwidth = reader.Double();
  values.grid_points_per_dim = reader.U32();
  values.grid_margin = reader.Double();
  values.points = reader.Doubles();
  return values;
}

ControlActionValues ReadControlAction(ByteReader& reader) {
  ControlActionValues values;
  values.controller_id = CString(reader.String());
  values.seq = reader.U64();
  values.u = reader.Doubles();
  values.status = CString(reader.String());
  values.solve_time_ms = reader.Double();
  values.error_message = CString(reader.String());
  values.error_field = CString(reader.String());
  values.step = reader.U64();
  values.v = reader.Doubles();
  values.fallback = (reader.U8() & 1) != 0;
  values.iterations = reader.U32();
  return values;
}

TightenReplyValues ReadTightenReply(ByteReader& reader) {
  TightenReplyValues values;
  values.client_id = CString(reader.String());
  values.request_id = reader.U64();
  values.status = CString(reader.String());
  values.error_message = CString(reader.String());
  values.error_field = CString(reader.String());
  values.epsilon = reader.Double();
  values.scenario_count = reader.U32();
  values.scenario_values = reader.Doubles();
  values.regularizers = reader.Doubles();
  values.robust_values = reader.Doubles();
  for (char flag : reader.String()) values.satisfied.push_back((flag & 1) != 0);
  values.has_linear = (reader.U8() & 1) != 0;
  values.b_tightened = reader.Double();
  return values;
}

bool SameAction(const ControlActionValues& a, const ControlActionValues& b) {
  return a.controller_id == b.controller_id && a.seq == b.seq && Same(a.u, b.u) && a.status == b.status &&
         Same(a.solve_time_ms, b.solve_time_ms) && a.error_message == b.error_message &&
         a.error_field == b.error_field && a.step == b.step && Same(a.v, b.v) && a.fallback == b.fallback &&
         a.iterations == b.iterations;
}

bool SameReply(const TightenReplyValues& a, const TightenReplyValues& b) {
  return a.client_id == b.client_id && a.request_id == b.request_id && a.status == b.status &&
         a.error_message == b.error_message && a.error_field == b.error_field && Same(a.epsilon, b.epsilon) &&
         a.scenario_count == b.scenario_count && Same(a.scenario_values, b.scenario_values) &&
         Same(a.regularizers, b.regularizers) && Same(a.robust_values, b.robust_values) &&
         a.satisfied == b.satisfied && a.has_linear == b.has_linear && Same(a.b_tightened, b.b_tightened);
}

Violation CheckMeasurement(const StateMeasurementValues& sent) {
  const drc_StateMeasurement sample = sent.View();
  const StatusOr<StateMeasurementValues> decoded = DecodeStateMeasurement(sample);
  const bool acceptable = !sent.controller_id.empty() && sent.controller_id.size() <= kMaxControllerIdLength &&
                          !sent.x.empty() && AllFinite(sent.x);
  if (!decoded.ok()) {
    // A size bound may refuse a long x; any other valid sample must pass.
    if (acceptable && decoded.status().field() != "/x") {
      return "a valid measurement was refused: " + decoded.status().ToString();
    }
    return CheckRefusal("DecodeStateMeasurement", decoded.status(), {"controller_id", "seq", "x"});
  }
  if (!acceptable) return "DecodeStateMeasurement accepted an empty id, an empty x or a non-finite x";
  if (decoded->controller_id != sent.controller_id || decoded->seq != sent.seq || !Same(decoded->x, sent.x)) {
    return "DecodeStateMeasurement changed the sample's values";
  }
  if (!Same(ToStepRequest(*decoded).x, sent.x)) return "ToStepRequest changed x";
  return std::nullopt;
}

Violation CheckTightenRequest(const TightenRequestValues& sent) {
  const drc_TightenRequest sample = sent.View();
  const TightenRequestValues copied = CopyTightenRequest(sample);
  const StatusOr<api::TightenRequest> decoded = DecodeTightenRequest(copied);
  if (!decoded.ok()) {
    return CheckRefusal("DecodeTightenRequest", decoded.status(),
                        {"client_id", "request_id", "constraint_kind", "expression", "linear_a", "linear_g",
                         "linear_b", "state_dimension", "uncertainty_dimension", "scenarios", "method", "epsilon",
                         "kernel_bandwidth", "grid_points_per_dim", "grid_margin", "points"});
  }
  // drcd sends an accepted request to a worker as JSON text (JobRunner::Run
  // dumps it): text that cannot be dumped would be answered "internal".
  try {
    (void)api::Encode(*decoded).dump();
  } catch (const std::exception& error) {
    return std::string("DecodeTightenRequest accepted a request that is not valid JSON text (not UTF-8?): ") +
           error.what();
  }
  for (const api::Vector& row : decoded->scenarios) {
    if (row.size() != sent.uncertainty_dimension) return "a decoded scenario row is not uncertainty_dimension long";
  }
  for (const api::Vector& row : decoded->points) {
    if (row.size() != sent.state_dimension) return "a decoded point is not state_dimension long";
  }
  const StatusOr<TightenRequestValues> encoded = EncodeTightenRequest(*decoded, copied.client_id, copied.request_id);
  if (!encoded.ok()) return "EncodeTightenRequest refuses what the decoder made: " + encoded.status().ToString();
  const drc_TightenRequest resent = encoded->View();
  const StatusOr<api::TightenRequest> again = DecodeTightenRequest(CopyTightenRequest(resent));
  if (!again.ok()) return "DecodeTightenRequest refuses what EncodeTightenRequest wrote: " + again.status().ToString();
  if (Encoded(*again) != Encoded(*decoded)) {
    return "decode(encode(request)) differs:\n  " + Encoded(*decoded).substr(0, 300) + "\n  " +
           Encoded(*again).substr(0, 300);
  }
  return std::nullopt;
}

Violation CheckControlAction(const ControlActionValues& sent) {
  const drc_ControlAction sample = sent.View();
  const ControlActionValues decoded = DecodeControlAction(sample);
  if (!SameAction(decoded, sent)) return "DecodeControlAction(View()) changed a value";
  // The answer to a step carries the step's values...
  api::StepResponse step;
  step.step = static_cast<std::int64_t>(sent.step & INT64_MAX);
  step.u = sent.u;
  step.v = sent.v;
  step.status = sent.status;
  step.fallback = sent.fallback;
  step.solve_time_ms = sent.solve_time_ms;
  step.iterations = static_cast<int>(sent.iterations & INT32_MAX);
  const ControlActionValues answer = EncodeControlAction(sent.controller_id, sent.seq, step);
  if (answer.controller_id != sent.controller_id || answer.seq != sent.seq || !Same(answer.u, step.u) ||
      !Same(answer.v, step.v) || answer.status != step.status || answer.fallback != step.fallback ||
      !Same(answer.solve_time_ms, step.solve_time_ms) || answer.step != static_cast<std::uint64_t>(step.step) ||
      answer.iterations != static_cast<std::uint32_t>(step.iterations) || !answer.error_message.empty()) {
    return "EncodeControlAction(step) does not carry the step's values";
  }
  if (!SameAction(DecodeControlAction(answer.View()), answer)) return "an encoded answer does not survive View()";
  // ... and the answer to a failure carries no u and the failure.
  const Status failure(StatusCode::kInvalidArgument, sent.error_message.empty() ? "bad" : sent.error_message,
                       sent.error_field);
  const ControlActionValues refused = EncodeControlAction(sent.controller_id, sent.seq, failure);
  if (!refused.u.empty() || refused.status != "invalid_argument" || refused.error_message != failure.message() ||
      refused.error_field != failure.field()) {
    return "EncodeControlAction(failure) does not carry the failure";
  }
  return std::nullopt;
}

Violation CheckTightenReply(TightenReplyValues sent) {
  const drc_TightenReply sample = sent.View();
  const TightenReplyValues decoded = DecodeTightenReply(sample);
  if (!SameReply(decoded, sent)) return "DecodeTightenReply(View()) changed a value";
  // The reply to a tightening carries one entry per point.
  api::TightenResponse response;
  response.epsilon = sent.epsilon;
  response.scenario_count = static_cast<int>(sent.scenario_count & INT32_MAX);
  const size_t points = std::min({sent.scenario_values.size(), sent.regularizers.size(), sent.robust_values.size(),
                                  sent.satisfied.size()});
  for (size_t i = 0; i < points; ++i) {
    api::TightenPoint point;
    point.scenario_value = sent.scenario_values[i];
    point.regularizer = sent.regularizers[i];
    point.robust_value = sent.robust_values[i];
    point.satisfied = sent.satisfied[i];
    response.points.push_back(point);
  }
  if (sent.has_linear) response.linear = api::LinearTightening{{}, sent.b_tightened, std::nullopt};
  TightenReplyValues reply = EncodeTightenReply(sent.client_id, sent.request_id, response);
  if (reply.status != "ok" || reply.robust_values.size() != points || reply.satisfied.size() != points ||
      reply.has_linear != sent.has_linear || (sent.has_linear && !Same(reply.b_tightened, sent.b_tightened))) {
    return "EncodeTightenReply(response) does not carry the response";
  }
  for (size_t i = 0; i < points; ++i) {
    if (!Same(reply.scenario_values[i], sent.scenario_values[i]) || !Same(reply.regularizers[i], sent.regularizers[i]) ||
        !Same(reply.robust_values[i], sent.robust_values[i]) || reply.satisfied[i] != sent.satisfied[i]) {
      return "EncodeTightenReply(response) changed point " + std::to_string(i);
    }
  }
  const drc_TightenReply resent = reply.View();  // changes no value of `reply`
  if (!SameReply(DecodeTightenReply(resent), reply)) return "an encoded reply does not survive View()";
  return std::nullopt;
}

}  // namespace

Violation CheckIdlCodecContract(std::string_view input) {
  ByteReader reader(input);
  switch (static_cast<SampleKind>(reader.U8() % kSampleKinds)) {
    case SampleKind::kStateMeasurement: return CheckMeasurement(ReadMeasurement(reader));
    case SampleKind::kTightenRequest: return CheckTightenRequest(ReadTightenRequest(reader));
    case SampleKind::kControlAction: return CheckControlAction(ReadControlAction(reader));
    case SampleKind::kTightenReply: return CheckTightenReply(ReadTightenReply(reader));
  }
  return std::nullopt;
}

std::string IdlInput(const StateMeasurementValues& measurement) {
  ByteWriter writer;
  writer.U8(static_cast<std::uint8_t>(SampleKind::kStateMeasurement));
  writer.String(measurement.controller_id);
  writer.U64(measurement.seq);
  writer.Doubles(measurement.x);
  return writer.bytes();
}

std::string IdlInput(const TightenRequestValues& request) {
  ByteWriter writer;
  writer.U8(static_cast<std::uint8_t>(SampleKind::kTightenRequest));
  writer.String(request.client_id);
  writer.U64(request.request_id);
  writer.String(request.constraint_kind);
  writer.String(request.expression);
  writer.Doubles(request.linear_a);
  writer.Doubles(request.linear_g);
  writer.Double(request.linear_b);
  writer.U32(request.state_dimension);
  writer.U32(request.uncertainty_dimension);
  writer.Doubles(request.scenarios);
  writer.String(request.method);
  writer.Double(request.epsilon);
  writer.Double(request.kernel_bandwidth);
  writer.U32(request.grid_points_per_dim);
  writer.Double(request.grid_margin);
  writer.Doubles(request.points);
  return writer.bytes();
}

std::string IdlInput(const ControlActionValues& action) {
  ByteWriter writer;
  writer.U8(static_cast<std::uint8_t>(SampleKind::kControlAction));
  writer.String(action.controller_id);
  writer.U64(action.seq);
  writer.Doubles(action.u);
  writer.String(action.status);
  writer.Double(action.solve_time_ms);
  writer.String(action.error_message);
  writer.String(action.error_field);
  writer.U64(action.step);
  writer.Doubles(action.v);
  writer.U8(action.fallback ? 1 : 0);
  writer.U32(action.iterations);
  return writer.bytes();
}

std::string IdlInput(const TightenReplyValues& reply) {
  ByteWriter writer;
  writer.U8(static_cast<std::uint8_t>(SampleKind::kTightenReply));
  writer.String(reply.client_id);
  writer.U64(reply.request_id);
  writer.String(reply.status);
  writer.String(reply.error_message);
  writer.String(reply.error_field);
  writer.Double(reply.epsilon);
  writer.U32(reply.scenario_count);
  writer.Doubles(reply.scenario_values);
  writer.Doubles(reply.regularizers);
  writer.Doubles(reply.robust_values);
  std::string flags;
  for (bool satisfied : reply.satisfied) flags.push_back(satisfied ? '\1' : '\0');
  writer.String(flags);
  writer.U8(reply.has_linear ? 1 : 0);
  writer.Double(reply.b_tightened);
  return writer.bytes();
}

}  // namespace drc::fuzz
