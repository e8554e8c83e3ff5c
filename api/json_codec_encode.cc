// The encoding half of api/json_codec.h (the decoders are in
// api/json_codec.cc): the model written as the wire shape the decoders
// accept, and the guard that no non-finite number leaves as a silent null.

#include "api/json_codec.h"

#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace drc::api {
namespace {

using nlohmann::json;

json EncodeSpec(const LinearSpec& linear) {
  json out = json::object({{"type", "linear"}, {"a", linear.a}, {"b", linear.b}});
  if (!linear.g.empty()) out["g"] = linear.g;
  return out;
}
json EncodeSpec(const ExpressionSpec& expression) {
  return json::object({{"type", "expression"}, {"expr", expression.expr}});
}
json EncodeSpec(const SvmSpec& svm) {
  return json::object({{"type", "svm"},
                       {"support_vectors", svm.support_vectors},
                       {"coefficients", svm.coefficients},
                       {"intercept", svm.intercept},
                       {"gamma", svm.gamma}});
}
json EncodeSpec(const MlpSpec& mlp) {
  json layers = json::array();
  for (const LayerSpec& layer : mlp.layers) {
    layers.push_back(json::object(
        {{"weights", layer.weights}, {"bias", layer.bias}, {"activation", layer.activation}}));
  }
  return json::object({{"type", "mlp"}, {"layers", std::move(layers)}});
}

template <typename T>
json EncodeEach(const std::vector<T>& items, json (*encode)(const T&)) {
  json out = json::array();
  for (const T& item : items) out.push_back(encode(item));
  return out;
}

json EncodeCertificate(const KernelCertificateModel& certificate) {
  return json::object({{"f0", certificate.f0},
                       {"alpha", certificate.alpha},
                       {"bandwidth", certificate.bandwidth},
                       {"support_points", certificate.support_points},
                       {"rkhs_norm", certificate.rkhs_norm}});
}

json EncodeTightenPoint(const TightenPoint& point) {
  json out = json::object({{"x", point.x},
                           {"scenario_value", point.scenario_value},
                           {"regularizer", point.regularizer},
                           {"robust_value", point.robust_value},
                           {"satisfied", point.satisfied},
                           {"argmax_scenario", point.argmax_scenario},
                           {"gradient", point.gradient}});
  if (point.certificate) out["certificate"] = EncodeCertificate(*point.certificate);
  if (point.status) out["status"] = *point.status;
  return out;
}

json EncodeProgramConstraint(const ProgramConstraintSpec& constraint) {
  json out = json::object({{"constraint", Encode(constraint.constraint)}});
  if (!constraint.scenarios.empty()) {
    out["scenarios"] = constraint.scenarios;
    out["method"] = Encode(constraint.method);
  }
  if (!constraint.variables.empty()) out["variables"] = constraint.variables;
  if (constraint.equality) out["equality"] = true;
  return out;
}

json EncodeConstraintReport(const ConstraintReport& report) {
  return json::object({{"robust_value", NullableNumber(report.robust_value)},
                       {"slack", NullableNumber(report.slack)},
                       {"satisfied", report.satisfied}});
}

json EncodeShift(const ShiftSpec& shift) {
  json out = json::object({{"train", shift.train}, {"test", shift.test}});
  if (shift.bandwidth) out["bandwidth"] = *shift.bandwidth;
  return out;
}

}  // namespace

json Encode(const ConstraintSpec& constraint) {
  return std::visit([](const auto& spec) { return EncodeSpec(spec); }, constraint);
}

json Encode(const MethodSpec& method) {
  json out = json::object({{"name", method.name}, {"epsilon", method.epsilon}});
  if (method.name == "kernel") {
    if (method.bandwidth) out["bandwidth"] = *method.bandwidth;
    out["grid"] = json::object(
        {{"points_per_dim", method.grid.points_per_dim}, {"margin", method.grid.margin}});
  }
  return out;
}

json Encode(const TightenRequest& request) {
  return json::object({{"constraint", Encode(request.constraint)},
                       {"scenarios", request.scenarios},
                       {"method", Encode(request.method)},
                       {"points", request.points}});
}

json Encode(const SolveRequest& request) {
  const VariablesSpec& variables = request.variables;
  json variables_out = json::object({{"dimension", variables.dimension}});
  if (!variables.lower.empty()) variables_out["lower"] = variables.lower;
  if (!variables.upper.empty()) variables_out["upper"] = variables.upper;
  if (!variables.initial.empty()) variables_out["initial"] = variables.initial;

  json objective = json::object();
  if (request.objective.expr) objective["expr"] = *request.objective.expr;
  if (const auto& quadratic = request.objective.quadratic) {
    objective["quadratic"] = json::object(
        {{"H", quadratic->H}, {"c", quadratic->c}, {"constant", quadratic->constant}});
  }
  const SolveOptionsSpec& options = request.options;
  return json::object({{"variables", std::move(variables_out)},
                       {"objective", std::move(objective)},
                       {"constraints", EncodeEach(request.constraints, EncodeProgramConstraint)},
                       {"options", json::object({{"solver", options.solver},
                                                 {"tolerance", options.tolerance},
                                                 {"max_iterations", options.max_iterations},
                                                 {"time_limit_s", options.time_limit_s},
                                                 {"print_level", options.print_level},
                                                 {"real_time_iterations", options.real_time_iterations}})}});
}

json Encode(const ScenarioCountRequest& request) {
  return json::object(
      {{"level", request.level}, {"beta", request.beta}, {"dimension", request.dimension}});
}

json Encode(const MmdRequest& request) {
  json out = json::object({{"x", request.x}, {"y", request.y}});
  if (request.bandwidth) out["bandwidth"] = *request.bandwidth;
  return out;
}

// "lemma1" is written without "method", as before the bootstrap, so that a
// client of this codec still talks to an older drcd; each method writes only
// the fields it reads (the decoder refuses the others).
json Encode(const RadiusRequest& request) {
  json out = json::object({{"n", request.n}, {"alpha", request.alpha}});
  if (request.method == "lemma1") {
    out["kernel_bound"] = request.kernel_bound;
  } else {
    out["method"] = request.method;
    out["samples"] = request.samples;
    out["resamples"] = request.resamples;
    if (request.bandwidth) out["bandwidth"] = *request.bandwidth;
    out["seed"] = request.seed;
  }
  if (request.shift) out["shift"] = EncodeShift(*request.shift);
  return out;
}

json Encode(const TightenResponse& response) {
  json out = json::object({{"method", Encode(response.method)},
                           {"epsilon", response.epsilon},
                           {"scenario_count", response.scenario_count},
                           {"points", EncodeEach(response.points, EncodeTightenPoint)}});
  if (response.linear) {
    out["linear"] =
        json::object({{"a", response.linear->a}, {"b_tightened", response.linear->b_tightened}});
    if (response.linear->status) out["linear"]["status"] = *response.linear->status;
  }
  return out;
}

json Encode(const SolveResponse& response) {
  json x = json::array();
  for (double entry : response.x) x.push_back(NullableNumber(entry));
  return json::object({{"status", response.status},
                       {"x", std::move(x)},
                       {"objective", NullableNumber(response.objective)},
                       {"constraints", EncodeEach(response.constraints, EncodeConstraintReport)},
                       {"iterations", response.iterations},
                       {"solve_time_ms", response.solve_time_ms},
                       {"solver", response.solver},
                       {"kkt_residual", NullableNumber(response.kkt_residual)}});
}

json Encode(const ScenarioCountResponse& response) {
  return json::object({{"simplified_bound", response.simplified_bound},
                       {"simplified", response.simplified},
                       {"exact", response.exact}});
}

json Encode(const MmdResponse& response) {
  return json::object({{"mmd2_unbiased", response.mmd2_unbiased},
                       {"mmd", response.mmd},
                       {"bandwidth", response.bandwidth}});
}

json Encode(const RadiusResponse& response) {
  json out = json::object({{"epsilon", response.epsilon},
                           {"concentration", response.concentration},
                           {"shift_mmd", response.shift_mmd},
                           {"method", response.method}});
  if (response.resamples) out["resamples"] = *response.resamples;
  if (response.bandwidth) out["bandwidth"] = *response.bandwidth;
  return out;
}

json NullableNumber(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

Status RequireFiniteNumbers(const json& document) {
  // Iterative, depth first: documents are shallow, but a response is no
  // place to spend stack on recursion either.
  std::vector<std::pair<const json*, std::string>> pending{{&document, ""}};
  while (!pending.empty()) {
    auto [value, pointer] = std::move(pending.back());
    pending.pop_back();
    if (value->is_number_float() && !std::isfinite(value->get<double>())) {
      return Status(StatusCode::kInternal,
                    "the answer has a non-finite number at " + (pointer.empty() ? std::string("\"\"") : pointer) +
                        " where the contract requires a number");
    }
    if (value->is_object()) {
      for (auto item = value->rbegin(); item != value->rend(); ++item) {
        pending.emplace_back(&*item, pointer + "/" + JsonPointerToken(item.key()));
      }
    } else if (value->is_array()) {
      for (size_t i = value->size(); i-- > 0;) pending.emplace_back(&(*value)[i], pointer + "/" + std::to_string(i));
    }
  }
  return Status();
}

}  // namespace drc::api
