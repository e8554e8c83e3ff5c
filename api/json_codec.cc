// The decoding half of api/json_codec.h (the encoders are in
// api/json_codec_encode.cc): the stateless requests and their answers, read
// with the one strict reader of the api layer (api/json_reader.h).

#include "api/json_codec.h"

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "api/json_reader.h"
#include "api/working_set.h"

namespace drc::api {
namespace {

using nlohmann::json;

using json_reader::DecodeDocument;
using json_reader::Entries;
using json_reader::IntegerRange;
using json_reader::kAnySize;
using json_reader::kNonEmpty;
using json_reader::kNonNegativeInteger;
using json_reader::kOpenUnitInterval;
using json_reader::kPositive;
using json_reader::kPositiveInteger;
using json_reader::NumberPolicy;
using json_reader::Range;
using json_reader::Reader;
using json_reader::SizeRange;

// The stateless requests' wording for a non-boolean; the controller codec
// says "must be true or false". An error message is part of what a client
// sees, so unifying the two would change a published answer.
constexpr const char* kNotBoolean = "must be a boolean";

// ---- constraints and methods -----------------------------------------------

constexpr Range kLinearCoefficient{-kMaxLinearCoefficient, kMaxLinearCoefficient, false, false};

void DecodeLinear(const Reader& reader, LinearSpec* linear) {
  if (!reader.AllowOnly({"type", "a", "g", "b"})) return;
  reader.Required("a").ReadNumbers(&linear->a, kNonEmpty, kLinearCoefficient);
  reader.Field("g").ReadNumbers(&linear->g, kAnySize, kLinearCoefficient);
  reader.Required("b").ReadNumber(&linear->b);
}

void DecodeExpression(const Reader& reader, ExpressionSpec* expression) {
  if (!reader.AllowOnly({"type", "expr"})) return;
  reader.Required("expr").ReadString(&expression->expr);
}

void DecodeSvm(const Reader& reader, SvmSpec* svm) {
  if (!reader.AllowOnly({"type", "support_vectors", "coefficients", "intercept", "gamma"})) return;
  reader.Required("support_vectors").ReadMatrix(&svm->support_vectors, kNonEmpty);
  Reader coefficients = reader.Required("coefficients");
  coefficients.ReadNumbers(&svm->coefficients, kNonEmpty);
  coefficients.Check(svm->coefficients.size() == svm->support_vectors.size(),
                     Entries(svm->coefficients.size()) + " but support_vectors has " +
                         std::to_string(svm->support_vectors.size()) + " rows");
  reader.Field("intercept").ReadNumber(&svm->intercept);
  reader.Required("gamma").ReadNumber(&svm->gamma, kPositive);
}

void DecodeLayer(const Reader& reader, LayerSpec* layer) {
  if (!reader.StrictObject({"weights", "bias", "activation"})) return;
  reader.Required("weights").ReadMatrix(&layer->weights, kNonEmpty);
  Reader bias = reader.Required("bias");
  bias.ReadNumbers(&layer->bias, kNonEmpty);
  bias.Check(layer->bias.size() == layer->weights.size(),
             Entries(layer->bias.size()) + " but weights has " +
                 std::to_string(layer->weights.size()) + " rows");
  reader.Field("activation")
      .ReadEnum(&layer->activation, {"tanh", "relu", "softplus", "sigmoid", "identity"});
}

// Layers must chain (inputs of one = outputs of the previous) and end in the
// scalar the constraint C(x, xi) is; both are local to the "layers" array.
void DecodeMlp(const Reader& reader, MlpSpec* mlp) {
  if (!reader.AllowOnly({"type", "layers"})) return;
  Reader layers = reader.Required("layers");
  layers.ReadArray(&mlp->layers, kNonEmpty, DecodeLayer);
  if (reader.failed() || mlp->layers.empty()) return;
  for (size_t i = 1; i < mlp->layers.size(); ++i) {
    size_t inputs = mlp->layers[i].weights[0].size();
    size_t previous_outputs = mlp->layers[i - 1].weights.size();
    layers.Element(i).Field("weights").Check(
        inputs == previous_outputs, "has rows of " + std::to_string(inputs) + " entries but layer " +
                                        std::to_string(i - 1) + " has " +
                                        std::to_string(previous_outputs) + " outputs");
  }
  size_t last = mlp->layers.size() - 1;
  size_t outputs = mlp->layers[last].weights.size();
  layers.Element(last).Field("weights").Check(
      outputs == 1, "has " + std::to_string(outputs) + " rows but the last layer must have 1 output");
}

void DecodeConstraintSpec(const Reader& reader, ConstraintSpec* constraint) {
  if (!reader.IsObject()) return;
  std::string type;
  reader.Required("type").ReadEnum(&type, {"linear", "expression", "svm", "mlp"});
  if (type == "linear") DecodeLinear(reader, &constraint->emplace<LinearSpec>());
  if (type == "expression") DecodeExpression(reader, &constraint->emplace<ExpressionSpec>());
  if (type == "svm") DecodeSvm(reader, &constraint->emplace<SvmSpec>());
  if (type == "mlp") DecodeMlp(reader, &constraint->emplace<MlpSpec>());
}

void DecodeGrid(const Reader& reader, GridSpec* grid) {
  if (!reader.StrictObject({"points_per_dim", "margin"})) return;
  // A grid needs both ends of each interval; 64^3 caps the support points.
  reader.Field("points_per_dim").ReadInteger(&grid->points_per_dim, IntegerRange{2, 64});
  reader.Field("margin").ReadNumber(&grid->margin, Range{0, kMaxGridMargin, false, false});
}

void DecodeMethodSpec(const Reader& reader, MethodSpec* method) {
  if (!reader.StrictObject({"name", "epsilon", "bandwidth", "grid"})) return;
  reader.Required("name").ReadEnum(&method->name, {"scenario", "gradient", "kernel", "rkhs_norm"});
  if (reader.failed()) return;
  // "scenario" ignores epsilon, but a sweep over methods may still send one.
  Reader epsilon = method->name == "scenario" ? reader.Field("epsilon") : reader.Required("epsilon");
  epsilon.ReadNumber(&method->epsilon, Range{0, method->name == "kernel" ? kMaxKernelEpsilon : kMaxEpsilon, false, false});
  if (method->name != "kernel") {
    reader.Field("bandwidth").Forbid("only allowed with name kernel");
    reader.Field("grid").Forbid("only allowed with name kernel");
  }
  reader.Field("bandwidth").ReadNumber(&method->bandwidth, Range{kMinBandwidth, kMaxBandwidth, false, false});
  reader.Field("grid").Decode(&method->grid, DecodeGrid);
}

// ---- tighten -----------------------------------------------------------------

void DecodeTighten(const Reader& reader, TightenRequest* request) {
  if (!reader.StrictObject({"constraint", "scenarios", "method", "points"})) return;
  reader.Required("constraint").Decode(&request->constraint, DecodeConstraintSpec);
  reader.Required("scenarios").ReadMatrix(&request->scenarios, kNonEmpty);
  reader.Required("method").Decode(&request->method, DecodeMethodSpec);
  // Optional: a linear constraint's answer (b_tightened) needs no points.
  reader.Field("points").ReadMatrix(&request->points, kAnySize);
}

void DecodeCertificate(const Reader& reader, KernelCertificateModel* certificate) {
  if (!reader.StrictObject({"f0", "alpha", "bandwidth", "support_points", "rkhs_norm"})) return;
  reader.Required("f0").ReadNumber(&certificate->f0);
  reader.Required("alpha").ReadNumbers(&certificate->alpha, kAnySize);
  reader.Required("bandwidth").ReadNumber(&certificate->bandwidth);
  reader.Required("support_points").ReadMatrix(&certificate->support_points, kAnySize);
  reader.Required("rkhs_norm").ReadNumber(&certificate->rkhs_norm);
}

void ReadSolveStatus(const Reader& reader, std::optional<std::string>* status) {
  if (!reader.active()) return;
  std::string name;
  reader.ReadEnum(&name, {"optimal", "infeasible", "iteration_limit", "time_limit", "numerical_error", "cancelled"});
  if (!reader.failed()) *status = std::move(name);
}

void DecodeTightenPoint(const Reader& reader, TightenPoint* point) {
  if (!reader.StrictObject({"x", "scenario_value", "regularizer", "robust_value", "satisfied",
                            "argmax_scenario", "gradient", "certificate", "status"})) {
    return;
  }
  reader.Required("x").ReadNumbers(&point->x, kAnySize);
  reader.Required("scenario_value").ReadNumber(&point->scenario_value);
  reader.Required("regularizer").ReadNumber(&point->regularizer);
  reader.Required("robust_value").ReadNumber(&point->robust_value);
  reader.Required("satisfied").ReadBoolean(&point->satisfied, kNotBoolean);
  reader.Required("argmax_scenario").ReadInteger(&point->argmax_scenario, kNonNegativeInteger);
  reader.Required("gradient").ReadNumbers(&point->gradient, kAnySize);
  reader.Field("certificate").Decode(&point->certificate, DecodeCertificate);
  ReadSolveStatus(reader.Field("status"), &point->status);
}

void DecodeLinearTightening(const Reader& reader, LinearTightening* linear) {
  if (!reader.StrictObject({"a", "b_tightened", "status"})) return;
  reader.Required("a").ReadNumbers(&linear->a, kAnySize);
  reader.Required("b_tightened").ReadNumber(&linear->b_tightened);
  ReadSolveStatus(reader.Field("status"), &linear->status);
}

void DecodeTightenResult(const Reader& reader, TightenResponse* response) {
  if (!reader.StrictObject({"method", "epsilon", "scenario_count", "linear", "points"})) return;
  reader.Required("method").Decode(&response->method, DecodeMethodSpec);
  reader.Required("epsilon").ReadNumber(&response->epsilon);
  reader.Required("scenario_count").ReadInteger(&response->scenario_count, kNonNegativeInteger);
  reader.Field("linear").Decode(&response->linear, DecodeLinearTightening);
  reader.Required("points").ReadArray(&response->points, kAnySize, DecodeTightenPoint);
}

// ---- solve -----------------------------------------------------------------

void DecodeVariables(const Reader& reader, VariablesSpec* variables) {
  if (!reader.StrictObject({"dimension", "lower", "upper", "initial"})) return;
  reader.Required("dimension").ReadInteger(&variables->dimension, kPositiveInteger);
  auto dimension = static_cast<size_t>(variables->dimension);
  for (auto [name, vector] : {std::pair{"lower", &variables->lower},
                              std::pair{"upper", &variables->upper},
                              std::pair{"initial", &variables->initial}}) {
    Reader field = reader.Field(name);
    field.ReadNumbers(vector, kAnySize);
    field.Check(vector->empty() || vector->size() == dimension,
                Entries(vector->size()) + " but dimension is " + std::to_string(dimension));
  }
  if (reader.failed() || variables->lower.empty() || variables->upper.empty()) return;
  for (size_t i = 0; i < dimension; ++i) {
    reader.Field("lower").Element(i).Check(variables->lower[i] <= variables->upper[i],
                                           "exceeds upper/" + std::to_string(i));
  }
}

void DecodeQuadratic(const Reader& reader, QuadraticObjective* quadratic) {
  if (!reader.StrictObject({"H", "c", "constant"})) return;
  Reader hessian = reader.Required("H");
  hessian.ReadMatrix(&quadratic->H, kNonEmpty);
  if (reader.failed()) return;
  size_t size = quadratic->H.size();
  hessian.Check(quadratic->H[0].size() == size, "must be square, is " + std::to_string(size) +
                                                    " x " + std::to_string(quadratic->H[0].size()));
  Reader linear = reader.Field("c");
  linear.ReadNumbers(&quadratic->c, kNonEmpty);
  linear.Check(quadratic->c.size() == size,
               Entries(quadratic->c.size()) + " but H has " + std::to_string(size) + " rows");
  // Absent c means a pure quadratic; filling it spares every consumer the case.
  if (quadratic->c.empty()) quadratic->c.assign(size, 0.0);
  reader.Field("constant").ReadNumber(&quadratic->constant);
}

void DecodeObjective(const Reader& reader, ObjectiveSpec* objective) {
  if (!reader.StrictObject({"expr", "quadratic"})) return;
  if (reader.Has("expr") == reader.Has("quadratic")) {
    return reader.Fail("must have exactly one of expr, quadratic");
  }
  reader.Field("expr").ReadString(&objective->expr);
  reader.Field("quadratic").Decode(&objective->quadratic, DecodeQuadratic);
}

void DecodeProgramConstraint(const Reader& reader, ProgramConstraintSpec* constraint) {
  if (!reader.StrictObject({"constraint", "scenarios", "method", "variables", "equality"})) return;
  reader.Required("constraint").Decode(&constraint->constraint, DecodeConstraintSpec);
  reader.Field("scenarios").ReadMatrix(&constraint->scenarios, kNonEmpty);
  reader.Field("variables").ReadArray(&constraint->variables, kAnySize,
                                      [](const Reader& entry, int* index) {
                                        entry.ReadInteger(index, kNonNegativeInteger);
                                      });
  reader.Field("equality").ReadBoolean(&constraint->equality, kNotBoolean);
  // A method without scenarios, or a robust equality, is a client mistake
  // (forgotten scenarios) that would otherwise be silently ignored.
  if (reader.Has("scenarios")) {
    reader.Field("method").Decode(&constraint->method, DecodeMethodSpec);
    reader.Field("equality").Check(!constraint->equality, "only allowed without scenarios");
  } else {
    reader.Field("method").Forbid("only allowed with scenarios");
  }
}

void DecodeOptions(const Reader& reader, SolveOptionsSpec* options) {
  if (!reader.StrictObject(
          {"solver", "tolerance", "max_iterations", "time_limit_s", "print_level", "real_time_iterations"})) {
    return;
  }
  reader.Field("solver").ReadEnum(&options->solver, {"auto", "sqp", "ipopt"});
  reader.Field("tolerance").ReadNumber(&options->tolerance, kPositive);
  reader.Field("max_iterations").ReadInteger(&options->max_iterations, kNonNegativeInteger);
  reader.Field("time_limit_s").ReadNumber(&options->time_limit_s, kPositive);
  reader.Field("print_level").ReadInteger(&options->print_level, IntegerRange{0, 12});  // Ipopt's
  reader.Field("real_time_iterations").ReadInteger(&options->real_time_iterations, IntegerRange{0, 100});
}

void DecodeSolve(const Reader& reader, SolveRequest* request) {
  if (!reader.StrictObject({"variables", "objective", "constraints", "options"})) return;
  reader.Required("variables").Decode(&request->variables, DecodeVariables);
  reader.Required("objective").Decode(&request->objective, DecodeObjective);
  reader.Field("constraints").ReadArray(&request->constraints, kAnySize, DecodeProgramConstraint);
  reader.Field("options").Decode(&request->options, DecodeOptions);
}

void DecodeConstraintReport(const Reader& reader, ConstraintReport* report) {
  if (!reader.StrictObject({"robust_value", "slack", "satisfied"})) return;
  reader.Required("robust_value").ReadNumber(&report->robust_value);
  reader.Required("slack").ReadNumber(&report->slack);
  reader.Required("satisfied").ReadBoolean(&report->satisfied, kNotBoolean);
}

void DecodeSolveResult(const Reader& reader, SolveResponse* response) {
  if (!reader.StrictObject(
          {"status", "x", "objective", "constraints", "iterations", "solve_time_ms", "solver", "kkt_residual"})) {
    return;
  }
  reader.Required("status").ReadEnum(
      &response->status, {"optimal", "infeasible", "iteration_limit", "time_limit", "numerical_error", "cancelled"});
  reader.Required("x").ReadNumbers(&response->x, kAnySize);
  reader.Required("objective").ReadNumber(&response->objective);
  reader.Required("constraints").ReadArray(&response->constraints, kAnySize,
                                           DecodeConstraintReport);
  reader.Required("iterations").ReadInteger(&response->iterations, kNonNegativeInteger);
  reader.Required("solve_time_ms").ReadNumber(&response->solve_time_ms);
  reader.Required("solver").ReadEnum(&response->solver, {"sqp", "ipopt"});
  reader.Required("kkt_residual").ReadNumber(&response->kkt_residual);
}

// ---- statistics ------------------------------------------------------------

void DecodeScenarioCount(const Reader& reader, ScenarioCountRequest* request) {
  if (!reader.StrictObject({"level", "beta", "dimension"})) return;
  reader.Required("level").ReadNumber(&request->level, kOpenUnitInterval);
  reader.Required("beta").ReadNumber(&request->beta, kOpenUnitInterval);
  reader.Required("dimension").ReadInteger(&request->dimension, kPositiveInteger);
}

void DecodeScenarioCountResult(const Reader& reader, ScenarioCountResponse* response) {
  if (!reader.StrictObject({"simplified_bound", "simplified", "exact"})) return;
  reader.Required("simplified_bound").ReadNumber(&response->simplified_bound);
  reader.Required("simplified").ReadInteger(&response->simplified, kNonNegativeInteger);
  reader.Required("exact").ReadInteger(&response->exact, kNonNegativeInteger);
}

// Two samples compared by an unbiased MMD: each needs two rows (the
// U-statistic divides by n(n-1)) and both live in one space.
void ReadSamplePair(const Reader& reader, std::string_view first_name, Matrix* first,
                    std::string_view second_name, Matrix* second) {
  for (auto [name, sample] : {std::pair{first_name, first}, std::pair{second_name, second}}) {
    Reader field = reader.Required(name);
    field.ReadMatrix(sample, kNonEmpty);
    field.Check(sample->size() >= 2, "must have at least 2 rows");
  }
  if (reader.failed()) return;
  size_t first_width = (*first)[0].size();
  size_t second_width = (*second)[0].size();
  reader.Field(second_name).Element(0).Check(
      second_width == first_width, Entries(second_width) + " but rows of " +
                                       std::string(first_name) + " have " +
                                       std::to_string(first_width));
}

void DecodeMmd(const Reader& reader, MmdRequest* request) {
  if (!reader.StrictObject({"x", "y", "bandwidth"})) return;
  ReadSamplePair(reader, "x", &request->x, "y", &request->y);
  reader.Field("bandwidth").ReadNumber(&request->bandwidth, kPositive);
}

void DecodeMmdResult(const Reader& reader, MmdResponse* response) {
  if (!reader.StrictObject({"mmd2_unbiased", "mmd", "bandwidth"})) return;
  reader.Required("mmd2_unbiased").ReadNumber(&response->mmd2_unbiased);
  reader.Required("mmd").ReadNumber(&response->mmd);
  reader.Required("bandwidth").ReadNumber(&response->bandwidth);
}

void DecodeShift(const Reader& reader, ShiftSpec* shift) {
  if (!reader.StrictObject({"train", "test", "bandwidth"})) return;
  ReadSamplePair(reader, "train", &shift->train, "test", &shift->test);
  reader.Field("bandwidth").ReadNumber(&shift->bandwidth, kPositive);
}

// The bootstrap's bounds (solvers/kernel/bootstrap_radius.h): its Gram
// matrix holds N^2 doubles (200 MB at 5000 rows), and B resamples cost B N^2
// multiply-adds (the service refuses B N^2 beyond its own bound).
constexpr SizeRange kBootstrapRows{2, 5000};
constexpr SizeRange kBootstrapColumns{1, 64};
constexpr IntegerRange kBootstrapResamples{1, 100000};

// "lemma1" needs only n (and C); "bootstrap" reads the samples, whose row
// count is n. A field the method does not read is refused rather than
// ignored, as a misspelt one is.
void DecodeRadius(const Reader& reader, RadiusRequest* request) {
  if (!reader.StrictObject({"method", "n", "alpha", "kernel_bound", "shift", "samples", "resamples", "bandwidth",
                            "seed"})) {
    return;
  }
  reader.Field("method").ReadEnum(&request->method, {"lemma1", "bootstrap"});
  if (reader.failed()) return;
  if (request->method == "bootstrap") {
    reader.Field("kernel_bound").Forbid("only allowed with method lemma1");
    reader.Required("samples").ReadMatrix(&request->samples, kBootstrapRows, kBootstrapColumns);
    if (reader.failed()) return;
    const int rows = static_cast<int>(request->samples.size());
    Reader n = reader.Field("n");
    request->n = rows;
    n.ReadInteger(&request->n, kPositiveInteger);
    n.Check(request->n == rows, "must equal the number of rows of samples (" + std::to_string(rows) + ")");
    reader.Required("alpha").ReadNumber(&request->alpha, kOpenUnitInterval);
    reader.Field("resamples").ReadInteger(&request->resamples, kBootstrapResamples);
    reader.Field("bandwidth").ReadNumber(&request->bandwidth, Range{kMinBandwidth, kMaxBandwidth, false, false});
    reader.Field("seed").ReadUnsigned(&request->seed);
  } else {
    for (std::string_view name : {"samples", "resamples", "bandwidth", "seed"}) {
      reader.Field(name).Forbid("only allowed with method bootstrap");
    }
    reader.Required("n").ReadInteger(&request->n, kPositiveInteger);
    reader.Required("alpha").ReadNumber(&request->alpha, kOpenUnitInterval);
    reader.Field("kernel_bound").ReadNumber(&request->kernel_bound, kPositive);
  }
  reader.Field("shift").Decode(&request->shift, DecodeShift);
}

// "method" may be absent: a drcd from before the bootstrap answered only
// Lemma 1, without naming it.
void DecodeRadiusResult(const Reader& reader, RadiusResponse* response) {
  if (!reader.StrictObject({"epsilon", "concentration", "shift_mmd", "method", "resamples", "bandwidth"})) return;
  reader.Required("epsilon").ReadNumber(&response->epsilon);
  reader.Required("concentration").ReadNumber(&response->concentration);
  reader.Required("shift_mmd").ReadNumber(&response->shift_mmd);
  reader.Field("method").ReadEnum(&response->method, {"lemma1", "bootstrap"});
  if (reader.failed()) return;
  if (response->method == "bootstrap") {
    int resamples = 0;
    reader.Required("resamples").ReadInteger(&resamples, kBootstrapResamples);
    if (reader.Has("resamples")) response->resamples = resamples;
    reader.Required("bandwidth").ReadNumber(&response->bandwidth);
  } else {
    reader.Field("resamples").Forbid("only allowed with method bootstrap");
    reader.Field("bandwidth").Forbid("only allowed with method bootstrap");
  }
}

}  // namespace

StatusOr<ConstraintSpec> DecodeConstraint(const json& value, const std::string& pointer) {
  return DecodeDocument<ConstraintSpec>(value, pointer, NumberPolicy::kFinite, DecodeConstraintSpec);
}
StatusOr<MethodSpec> DecodeMethod(const json& value, const std::string& pointer) {
  return DecodeDocument<MethodSpec>(value, pointer, NumberPolicy::kFinite, DecodeMethodSpec);
}

StatusOr<TightenRequest> DecodeTightenRequest(const json& value) {
  StatusOr<TightenRequest> request = DecodeDocument<TightenRequest>(value, "", NumberPolicy::kFinite, DecodeTighten);
  if (!request.ok()) return request;
  DRC_RETURN_IF_ERROR(CheckWorkingSet(EstimateTightenWorkingSet(*request)));
  return request;
}
StatusOr<SolveRequest> DecodeSolveRequest(const json& value) {
  StatusOr<SolveRequest> request = DecodeDocument<SolveRequest>(value, "", NumberPolicy::kFinite, DecodeSolve);
  if (!request.ok()) return request;
  DRC_RETURN_IF_ERROR(CheckWorkingSet(EstimateSolveWorkingSet(*request)));
  return request;
}
StatusOr<ScenarioCountRequest> DecodeScenarioCountRequest(const json& value) {
  return DecodeDocument<ScenarioCountRequest>(value, "", NumberPolicy::kFinite, DecodeScenarioCount);
}
StatusOr<MmdRequest> DecodeMmdRequest(const json& value) {
  return DecodeDocument<MmdRequest>(value, "", NumberPolicy::kFinite, DecodeMmd);
}
StatusOr<RadiusRequest> DecodeRadiusRequest(const json& value) {
  return DecodeDocument<RadiusRequest>(value, "", NumberPolicy::kFinite, DecodeRadius);
}

StatusOr<TightenResponse> DecodeTightenResponse(const json& value) {
  return DecodeDocument<TightenResponse>(value, "", NumberPolicy::kAllowNonFinite,
                                         DecodeTightenResult);
}
StatusOr<SolveResponse> DecodeSolveResponse(const json& value) {
  return DecodeDocument<SolveResponse>(value, "", NumberPolicy::kAllowNonFinite, DecodeSolveResult);
}
StatusOr<ScenarioCountResponse> DecodeScenarioCountResponse(const json& value) {
  return DecodeDocument<ScenarioCountResponse>(value, "", NumberPolicy::kAllowNonFinite,
                                               DecodeScenarioCountResult);
}
StatusOr<MmdResponse> DecodeMmdResponse(const json& value) {
  return DecodeDocument<MmdResponse>(value, "", NumberPolicy::kAllowNonFinite, DecodeMmdResult);
}
StatusOr<RadiusResponse> DecodeRadiusResponse(const json& value) {
  return DecodeDocument<RadiusResponse>(value, "", NumberPolicy::kAllowNonFinite,
                                        DecodeRadiusResult);
}

}  // namespace drc::api
