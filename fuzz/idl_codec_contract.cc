#include "fuzz/idl_codec_contract.h"

#include <bit>
#include <concepts>
#include <cmath>
#include <cstdint>
#include <exception>
#include <type_traits>
#include <vector>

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
Status CheckRefusal(std::string_view what, const Status& status, std::initializer_list<std::string_view> members) {
  if (status.code() != StatusCode::kInvalidArgument && status.code() != StatusCode::kResourceExhausted) {
    return ContractBroken(std::string(what) + " refused with " + status.ToString() + ", not invalid_argument",
                          status.field());
  }
  const std::string& field = status.field();
  if (field.size() < 2 || field[0] != '/') {
    return ContractBroken(std::string(what) + " refused at '" + field + "', not a member", field);
  }
  const std::string_view member = std::string_view(field).substr(1, field.find('/', 1) - 1);
  for (std::string_view name : members) {
    if (member == name) return Status();
  }
  return ContractBroken(std::string(what) + " refused at '" + field + "', which is no member of the IDL struct", field);
}

std::string Encoded(const api::TightenRequest& request) { return api::Encode(request).dump(); }

// A sample type, const or not.
template <typename T, typename Sample>
concept SampleOf = std::same_as<std::remove_const_t<T>, Sample>;

// Each sample's fields in declaration order, handed to `fields` as one
// member of every sample in `samples` at a time: the one field list that
// reads a fuzz input (FieldReader), writes a seed (FieldWriter) and compares
// two samples (FieldComparer).
template <typename Fields, SampleOf<StateMeasurementValues>... Samples>
void SampleFields(Fields& fields, Samples&... samples) {
  fields.String(samples.controller_id...);
  fields.U64(samples.seq...);
  fields.Doubles(samples.x...);
}

template <typename Fields, SampleOf<TightenRequestValues>... Samples>
void SampleFields(Fields& fields, Samples&... samples) {
  fields.String(samples.client_id...);
  fields.U64(samples.request_id...);
  fields.String(samples.constraint_kind...);
  fields.String(samples.expression...);
  fields.Doubles(samples.linear_a...);
  fields.Doubles(samples.linear_g...);
  fields.Double(samples.linear_b...);
  fields.U32(samples.state_dimension...);
  fields.U32(samples.uncertainty_dimension...);
  fields.Doubles(samples.scenarios...);
  fields.String(samples.method...);
  fields.Double(samples.epsilon...);
  fields.Double(samples.kernel_bandwidth...);
  fields.U32(samples.grid_points_per_dim...);
  fields.Double(samples.grid_margin...);
  fields.Doubles(samples.points...);
}

template <typename Fields, SampleOf<ControlActionValues>... Samples>
void SampleFields(Fields& fields, Samples&... samples) {
  fields.String(samples.controller_id...);
  fields.U64(samples.seq...);
  fields.Doubles(samples.u...);
  fields.String(samples.status...);
  fields.Double(samples.solve_time_ms...);
  fields.String(samples.error_message...);
  fields.String(samples.error_field...);
  fields.U64(samples.step...);
  fields.Doubles(samples.v...);
  fields.Flag(samples.fallback...);
  fields.U32(samples.iterations...);
  fields.String(samples.solver...);
  fields.Double(samples.kkt_residual...);
}

template <typename Fields, SampleOf<TightenReplyValues>... Samples>
void SampleFields(Fields& fields, Samples&... samples) {
  fields.String(samples.client_id...);
  fields.U64(samples.request_id...);
  fields.String(samples.status...);
  fields.String(samples.error_message...);
  fields.String(samples.error_field...);
  fields.Double(samples.epsilon...);
  fields.U32(samples.scenario_count...);
  fields.Doubles(samples.scenario_values...);
  fields.Doubles(samples.regularizers...);
  fields.Doubles(samples.robust_values...);
  fields.Flags(samples.satisfied...);
  fields.Flag(samples.has_linear...);
  fields.Double(samples.b_tightened...);
}

// Fills a sample from a fuzz input. A string stops at its first NUL, as a
// C sample's would; a flag is a byte's lowest bit; a list of flags is a
// string of such bytes.
struct FieldReader {
  ByteReader& reader;
  void String(std::string& value) { value = CString(reader.String()); }
  void U64(std::uint64_t& value) { value = reader.U64(); }
  void U32(std::uint32_t& value) { value = reader.U32(); }
  void Double(double& value) { value = reader.Double(); }
  void Doubles(std::vector<double>& values) { values = reader.Doubles(); }
  void Flag(bool& value) { value = (reader.U8() & 1) != 0; }
  void Flags(std::vector<bool>& values) {
    for (char flag : reader.String()) values.push_back((flag & 1) != 0);
  }
};

// Writes a sample as FieldReader reads it.
struct FieldWriter {
  ByteWriter& writer;
  void String(const std::string& value) { writer.String(value); }
  void U64(std::uint64_t value) { writer.U64(value); }
  void U32(std::uint32_t value) { writer.U32(value); }
  void Double(double value) { writer.Double(value); }
  void Doubles(const std::vector<double>& values) { writer.Doubles(values); }
  void Flag(bool value) { writer.U8(value ? 1 : 0); }
  void Flags(const std::vector<bool>& values) {
    std::string flags;
    for (bool value : values) flags.push_back(value ? '\1' : '\0');
    writer.String(flags);
  }
};

// Whether two samples hold the same values: numbers bit for bit (NaN
// matching NaN), strings and flags equal.
struct FieldComparer {
  bool same = true;
  void String(const std::string& a, const std::string& b) { same = same && a == b; }
  void U64(std::uint64_t a, std::uint64_t b) { same = same && a == b; }
  void U32(std::uint32_t a, std::uint32_t b) { same = same && a == b; }
  void Double(double a, double b) { same = same && Same(a, b); }
  void Doubles(const std::vector<double>& a, const std::vector<double>& b) { same = same && Same(a, b); }
  void Flag(bool a, bool b) { same = same && a == b; }
  void Flags(const std::vector<bool>& a, const std::vector<bool>& b) { same = same && a == b; }
};

template <typename Sample>
Sample ReadSample(ByteReader& reader) {
  Sample sample;
  FieldReader fields{reader};
  SampleFields(fields, sample);
  return sample;
}

template <typename Sample>
std::string WriteSample(SampleKind kind, const Sample& sample) {
  ByteWriter writer;
  writer.U8(static_cast<std::uint8_t>(kind));
  FieldWriter fields{writer};
  SampleFields(fields, sample);
  return writer.bytes();
}

template <typename Sample>
bool SameSample(const Sample& a, const Sample& b) {
  FieldComparer comparer;
  SampleFields(comparer, a, b);
  return comparer.same;
}

Status CheckMeasurement(const StateMeasurementValues& sent) {
  const drc_StateMeasurement sample = sent.View();
  const StatusOr<StateMeasurementValues> decoded = DecodeStateMeasurement(sample);
  const bool acceptable = !sent.controller_id.empty() && sent.controller_id.size() <= kMaxControllerIdLength &&
                          !sent.x.empty() && AllFinite(sent.x);
  if (!decoded.ok()) {
    // A size bound may refuse a long x; any other valid sample must pass.
    if (acceptable && decoded.status().field() != "/x") {
      return ContractBroken("a valid measurement was refused: " + decoded.status().ToString(),
                            decoded.status().field());
    }
    return CheckRefusal("DecodeStateMeasurement", decoded.status(), {"controller_id", "seq", "x"});
  }
  if (!acceptable) return ContractBroken("DecodeStateMeasurement accepted an empty id, an empty x or a non-finite x");
  if (decoded->controller_id != sent.controller_id || decoded->seq != sent.seq || !Same(decoded->x, sent.x)) {
    return ContractBroken("DecodeStateMeasurement changed the sample's values");
  }
  if (!Same(ToStepRequest(*decoded).x, sent.x)) return ContractBroken("ToStepRequest changed x", "/x");
  return Status();
}

Status CheckTightenRequest(const TightenRequestValues& sent) {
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
    return ContractBroken(
        std::string("DecodeTightenRequest accepted a request that is not valid JSON text (not UTF-8?): ") +
        error.what());
  }
  for (const api::Vector& row : decoded->scenarios) {
    if (row.size() != sent.uncertainty_dimension) {
      return ContractBroken("a decoded scenario row is not uncertainty_dimension long");
    }
  }
  for (const api::Vector& row : decoded->points) {
    if (row.size() != sent.state_dimension) return ContractBroken("a decoded point is not state_dimension long");
  }
  const StatusOr<TightenRequestValues> encoded = EncodeTightenRequest(*decoded, copied.client_id, copied.request_id);
  if (!encoded.ok()) {
    return ContractBroken("EncodeTightenRequest refuses what the decoder made: " + encoded.status().ToString());
  }
  const drc_TightenRequest resent = encoded->View();
  const StatusOr<api::TightenRequest> again = DecodeTightenRequest(CopyTightenRequest(resent));
  if (!again.ok()) {
    return ContractBroken("DecodeTightenRequest refuses what EncodeTightenRequest wrote: " + again.status().ToString());
  }
  if (Encoded(*again) != Encoded(*decoded)) {
    return ContractBroken("decode(encode(request)) differs:\n  " + Encoded(*decoded).substr(0, 300) + "\n  " +
                          Encoded(*again).substr(0, 300));
  }
  return Status();
}

Status CheckControlAction(const ControlActionValues& sent) {
  const drc_ControlAction sample = sent.View();
  const ControlActionValues decoded = DecodeControlAction(sample);
  if (!SameSample(decoded, sent)) return ContractBroken("DecodeControlAction(View()) changed a value");
  // The answer to a step carries the step's values...
  api::StepResponse step;
  step.step = static_cast<std::int64_t>(sent.step & INT64_MAX);
  step.u = sent.u;
  step.v = sent.v;
  step.status = sent.status;
  step.fallback = sent.fallback;
  step.solve_time_ms = sent.solve_time_ms;
  step.iterations = static_cast<int>(sent.iterations & INT32_MAX);
  step.solver = sent.solver;
  step.kkt_residual = sent.kkt_residual;
  const ControlActionValues answer = EncodeControlAction(sent.controller_id, sent.seq, step);
  if (answer.controller_id != sent.controller_id || answer.seq != sent.seq || !Same(answer.u, step.u) ||
      !Same(answer.v, step.v) || answer.status != step.status || answer.fallback != step.fallback ||
      !Same(answer.solve_time_ms, step.solve_time_ms) || answer.step != static_cast<std::uint64_t>(step.step) ||
      answer.iterations != static_cast<std::uint32_t>(step.iterations) || answer.solver != step.solver ||
      !Same(answer.kkt_residual, step.kkt_residual) || !answer.error_message.empty()) {
    return ContractBroken("EncodeControlAction(step) does not carry the step's values");
  }
  if (!SameSample(DecodeControlAction(answer.View()), answer)) {
    return ContractBroken("an encoded answer does not survive View()");
  }
  // ... and the answer to a failure carries no u and the failure.
  const Status failure(StatusCode::kInvalidArgument, sent.error_message.empty() ? "bad" : sent.error_message,
                       sent.error_field);
  const ControlActionValues refused = EncodeControlAction(sent.controller_id, sent.seq, failure);
  if (!refused.u.empty() || refused.status != "invalid_argument" || refused.error_message != failure.message() ||
      refused.error_field != failure.field()) {
    return ContractBroken("EncodeControlAction(failure) does not carry the failure");
  }
  return Status();
}

Status CheckTightenReply(TightenReplyValues sent) {
  const drc_TightenReply sample = sent.View();
  const TightenReplyValues decoded = DecodeTightenReply(sample);
  if (!SameSample(decoded, sent)) return ContractBroken("DecodeTightenReply(View()) changed a value");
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
    return ContractBroken("EncodeTightenReply(response) does not carry the response");
  }
  for (size_t i = 0; i < points; ++i) {
    if (!Same(reply.scenario_values[i], sent.scenario_values[i]) || !Same(reply.regularizers[i], sent.regularizers[i]) ||
        !Same(reply.robust_values[i], sent.robust_values[i]) || reply.satisfied[i] != sent.satisfied[i]) {
      return ContractBroken("EncodeTightenReply(response) changed point " + std::to_string(i));
    }
  }
  const drc_TightenReply resent = reply.View();  // changes no value of `reply`
  if (!SameSample(DecodeTightenReply(resent), reply)) return ContractBroken("an encoded reply does not survive View()");
  return Status();
}

}  // namespace

Status CheckIdlCodecContract(std::string_view input) {
  ByteReader reader(input);
  switch (static_cast<SampleKind>(reader.U8() % kSampleKinds)) {
    case SampleKind::kStateMeasurement: return CheckMeasurement(ReadSample<StateMeasurementValues>(reader));
    case SampleKind::kTightenRequest: return CheckTightenRequest(ReadSample<TightenRequestValues>(reader));
    case SampleKind::kControlAction: return CheckControlAction(ReadSample<ControlActionValues>(reader));
    case SampleKind::kTightenReply: return CheckTightenReply(ReadSample<TightenReplyValues>(reader));
  }
  return Status();
}

std::string IdlInput(const StateMeasurementValues& measurement) {
  return WriteSample(SampleKind::kStateMeasurement, measurement);
}

std::string IdlInput(const TightenRequestValues& request) { return WriteSample(SampleKind::kTightenRequest, request); }

std::string IdlInput(const ControlActionValues& action) { return WriteSample(SampleKind::kControlAction, action); }

std::string IdlInput(const TightenReplyValues& reply) { return WriteSample(SampleKind::kTightenReply, reply); }

}  // namespace drc::fuzz
