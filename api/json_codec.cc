#include "api/json_codec.h"

#include "api/working_set.h"

#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace drc::api {
namespace {

using nlohmann::json;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// ---- small text helpers ----------------------------------------------------

// Shortest text that reads back as `value`, so messages show "0.5", not "0.500000".
std::string NumberText(double value) {
  char buffer[32];
  auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return error == std::errc() ? std::string(buffer, end) : std::to_string(value);
}

std::string Join(std::initializer_list<std::string_view> names) {
  std::string text;
  for (std::string_view name : names) {
    if (!text.empty()) text += ", ";
    text += name;
  }
  return text;
}

// ---- ranges ----------------------------------------------------------------

// An interval a number must lie in; the message is derived from it so that
// the check and its explanation cannot drift apart.
struct Range {
  double lower = -kInfinity;
  double upper = kInfinity;
  bool lower_open = false;
  bool upper_open = false;

  bool Contains(double value) const {
    bool above = lower_open ? value > lower : value >= lower;
    bool below = upper_open ? value < upper : value <= upper;
    return above && below;
  }
  std::string Message() const {
    if (std::isfinite(lower) && std::isfinite(upper)) {
      return std::string("must be in ") + (lower_open ? "(" : "[") + NumberText(lower) + ", " +
             NumberText(upper) + (upper_open ? ")" : "]");
    }
    if (std::isfinite(lower)) return std::string("must be ") + (lower_open ? "> " : ">= ") + NumberText(lower);
    return std::string("must be ") + (upper_open ? "< " : "<= ") + NumberText(upper);
  }
};
constexpr Range kAnyNumber{};
constexpr Range kNonNegative{0, kInfinity, false, false};
constexpr Range kPositive{0, kInfinity, true, false};
constexpr Range kOpenUnitInterval{0, 1, true, true};

// Bounds for integer fields; the default is what fits the model's `int`.
struct IntegerRange {
  int64_t lower = INT_MIN;
  int64_t upper = INT_MAX;

  bool Contains(int64_t value) const { return value >= lower && value <= upper; }
  // Names only the violated bound when the other one is merely int's limit.
  std::string Message(int64_t value) const {
    if (value < lower && upper == INT_MAX) return "must be >= " + std::to_string(lower);
    if (value > upper && lower == INT_MIN) return "must be <= " + std::to_string(upper);
    return "must be between " + std::to_string(lower) + " and " + std::to_string(upper);
  }
};
constexpr IntegerRange kNonNegativeInteger{0, INT_MAX};
constexpr IntegerRange kPositiveInteger{1, INT_MAX};

// Whether an array may be empty.
enum class Length { kAny, kNonEmpty };

// Requests must be finite; responses may carry NaN (see json_codec.h).
enum class NumberPolicy { kFinite, kAllowNonFinite };

// ---- the reader ------------------------------------------------------------

// State shared by all readers of one decode. Only the first failure is kept:
// it is the one the caller can act on, and later ones are often consequences.
class DecodeContext {
 public:
  explicit DecodeContext(NumberPolicy policy) : policy_(policy) {}

  void Fail(const std::string& pointer, std::string message) {
    if (status_.ok()) status_ = Status::Invalid(pointer, std::move(message));
  }
  bool failed() const { return !status_.ok(); }
  NumberPolicy policy() const { return policy_; }
  const Status& status() const { return status_; }

 private:
  NumberPolicy policy_;
  Status status_;
};

// A cursor on one JSON value and its pointer. A reader for an absent field is
// inactive: every read on it is a no-op that leaves the target (the model's
// default) untouched, so optional fields need no special code. After the
// first failure every reader turns inactive, so decoders never need to test
// for errors between reads; they only guard code that indexes decoded data.
class Reader {
 public:
  Reader(const json* value, std::string pointer, DecodeContext* context)
      : value_(value), pointer_(std::move(pointer)), context_(context) {}

  bool active() const { return value_ != nullptr && !context_->failed(); }
  bool failed() const { return context_->failed(); }

  void Fail(std::string message) const { context_->Fail(pointer_, std::move(message)); }
  // Reports `message` when the field is present and `condition` is false.
  void Check(bool condition, std::string message) const {
    if (active() && !condition) Fail(std::move(message));
  }
  // Reports `message` when the field is present at all.
  void Forbid(std::string message) const { Check(false, std::move(message)); }

  // -- objects
  bool IsObject() const {
    if (!active()) return false;
    if (value_->is_object()) return true;
    Fail("must be an object");
    return false;
  }
  // Objects are strict: a misspelt optional field would otherwise be
  // silently ignored and the default used instead.
  bool AllowOnly(std::initializer_list<std::string_view> names) const {
    if (!active()) return false;
    for (const auto& [key, unused] : value_->items()) {
      bool known = false;
      for (std::string_view name : names) known = known || key == name;
      if (!known) {
        Field(key).Fail("unknown field");
        return false;
      }
    }
    return true;
  }
  bool StrictObject(std::initializer_list<std::string_view> names) const {
    return IsObject() && AllowOnly(names);
  }
  bool Has(std::string_view name) const { return active() && value_->contains(name); }
  Reader Field(std::string_view name) const {
    const json* child = nullptr;
    if (active()) {
      auto found = value_->find(name);
      if (found != value_->end()) child = &*found;
    }
    return Reader(child, pointer_ + "/" + JsonPointerToken(name), context_);
  }
  Reader Required(std::string_view name) const {
    Reader child = Field(name);
    if (active() && child.value_ == nullptr) child.Fail("is required");
    return child;
  }

  // -- arrays
  Reader Element(size_t index) const {
    bool inside = active() && value_->is_array() && index < value_->size();
    return Reader(inside ? &(*value_)[index] : nullptr, pointer_ + "/" + std::to_string(index),
                  context_);
  }
  template <typename T, typename ReadElement>
  void ReadArray(std::vector<T>* target, Length length, ReadElement read_element) const {
    if (!IsArray(length)) return;
    std::vector<T> items(value_->size());
    for (size_t i = 0; i < items.size() && !failed(); ++i) read_element(Element(i), &items[i]);
    if (!failed()) *target = std::move(items);
  }
  // Reads numbers without a Reader per element: scenario sets run to
  // hundreds of thousands of numbers, and pointers are only needed on error.
  void ReadNumbers(Vector* target, Length length, Range range = kAnyNumber) const {
    if (!IsArray(length)) return;
    Vector numbers(value_->size());
    for (size_t i = 0; i < numbers.size(); ++i) {
      if (std::optional<std::string> problem = ToNumber((*value_)[i], range, &numbers[i])) {
        return Element(i).Fail(std::move(*problem));
      }
    }
    *target = std::move(numbers);
  }
  // Rows are never empty and all have row 0's length.
  void ReadMatrix(Matrix* target, Length length) const {
    if (!IsArray(length)) return;
    Matrix rows(value_->size());
    for (size_t i = 0; i < rows.size(); ++i) {
      Reader row = Element(i);
      row.ReadNumbers(&rows[i], Length::kNonEmpty);
      if (failed()) return;
      if (rows[i].size() != rows[0].size()) {
        return row.Fail("has " + std::to_string(rows[i].size()) + " entries but row 0 has " +
                        std::to_string(rows[0].size()));
      }
    }
    *target = std::move(rows);
  }

  // -- nested objects, decoded by a `void(const Reader&, T*)` function
  template <typename T, typename DecodeFunction>
  void Decode(T* target, DecodeFunction decode) const {
    if (active()) decode(*this, target);
  }
  template <typename T, typename DecodeFunction>
  void Decode(std::optional<T>* target, DecodeFunction decode) const {
    if (active()) decode(*this, &target->emplace());
  }

  // -- scalars
  void ReadNumber(double* target, Range range = kAnyNumber) const {
    if (!active()) return;
    double number = 0;
    if (std::optional<std::string> problem = ToNumber(*value_, range, &number)) {
      return Fail(std::move(*problem));
    }
    *target = number;
  }
  void ReadNumber(std::optional<double>* target, Range range = kAnyNumber) const {
    if (!active()) return;
    double number = 0;
    ReadNumber(&number, range);
    if (!failed()) *target = number;
  }
  void ReadInteger(int* target, IntegerRange range = {}) const {
    if (!active()) return;
    std::optional<int64_t> integer = ToInteger(*value_);
    if (!integer) return Fail("must be an integer");
    if (!range.Contains(*integer)) return Fail(range.Message(*integer));
    *target = static_cast<int>(*integer);
  }
  void ReadBoolean(bool* target) const {
    if (!active()) return;
    if (!value_->is_boolean()) return Fail("must be a boolean");
    *target = value_->get<bool>();
  }
  // Strings in the model are names or expressions; an empty one is never meant.
  void ReadString(std::string* target) const {
    if (!active()) return;
    if (!value_->is_string()) return Fail("must be a string");
    if (value_->get_ref<const std::string&>().empty()) return Fail("must not be empty");
    *target = value_->get<std::string>();
  }
  void ReadString(std::optional<std::string>* target) const {
    if (!active()) return;
    std::string text;
    ReadString(&text);
    if (!failed()) *target = std::move(text);
  }
  void ReadEnum(std::string* target, std::initializer_list<std::string_view> names) const {
    if (!active()) return;
    if (value_->is_string()) {
      const std::string& text = value_->get_ref<const std::string&>();
      for (std::string_view name : names) {
        if (text == name) {
          *target = text;
          return;
        }
      }
    }
    Fail("must be one of " + Join(names));
  }

 private:
  bool IsArray(Length length) const {
    if (!active()) return false;
    if (!value_->is_array()) {
      Fail("must be an array");
      return false;
    }
    if (length == Length::kNonEmpty && value_->empty()) {
      Fail("must not be empty");
      return false;
    }
    return true;
  }
  // Returns the problem with `value`, or nullopt after storing it in `number`.
  std::optional<std::string> ToNumber(const json& value, Range range, double* number) const {
    bool lenient = context_->policy() == NumberPolicy::kAllowNonFinite;
    if (lenient && value.is_null()) {
      *number = std::numeric_limits<double>::quiet_NaN();
      return std::nullopt;
    }
    if (!value.is_number()) return "must be a number";
    *number = value.get<double>();
    if (!std::isfinite(*number)) {
      if (lenient) return std::nullopt;
      return "must be a finite number";
    }
    if (!range.Contains(*number)) return range.Message();
    return std::nullopt;
  }
  // Accepts 3 and 3.0 (some encoders write every number as a double);
  // saturates out-of-range values so that the range check reports them.
  static std::optional<int64_t> ToInteger(const json& value) {
    if (value.is_number_unsigned()) {
      auto unsigned_value = value.get<uint64_t>();
      return unsigned_value > uint64_t{INT64_MAX} ? INT64_MAX : static_cast<int64_t>(unsigned_value);
    }
    if (value.is_number_integer()) return value.get<int64_t>();
    if (!value.is_number_float()) return std::nullopt;
    double number = value.get<double>();
    if (!std::isfinite(number) || number != std::floor(number)) return std::nullopt;
    if (number >= 9.0e18) return INT64_MAX;
    if (number <= -9.0e18) return INT64_MIN;
    return static_cast<int64_t>(number);
  }

  const json* value_;
  std::string pointer_;
  DecodeContext* context_;
};

// Runs `decode` on `value` and turns the context's verdict into a StatusOr.
template <typename T, typename DecodeFunction>
StatusOr<T> DecodeDocument(const json& value, const std::string& pointer, NumberPolicy policy,
                           DecodeFunction decode) {
  DecodeContext context(policy);
  T result{};
  decode(Reader(&value, pointer, &context), &result);
  if (context.failed()) return context.status();
  return result;
}

std::string Entries(size_t count) { return "has " + std::to_string(count) + " entries"; }

// ---- constraints and methods -----------------------------------------------

constexpr Range kLinearCoefficient{-kMaxLinearCoefficient, kMaxLinearCoefficient, false, false};

void DecodeLinear(const Reader& reader, LinearSpec* linear) {
  if (!reader.AllowOnly({"type", "a", "g", "b"})) return;
  reader.Required("a").ReadNumbers(&linear->a, Length::kNonEmpty, kLinearCoefficient);
  reader.Field("g").ReadNumbers(&linear->g, Length::kAny, kLinearCoefficient);
  reader.Required("b").ReadNumber(&linear->b);
}

void DecodeExpression(const Reader& reader, ExpressionSpec* expression) {
  if (!reader.AllowOnly({"type", "expr"})) return;
  reader.Required("expr").ReadString(&expression->expr);
}

void DecodeSvm(const Reader& reader, SvmSpec* svm) {
  if (!reader.AllowOnly({"type", "support_vectors", "coefficients", "intercept", "gamma"})) return;
  reader.Required("support_vectors").ReadMatrix(&svm->support_vectors, Length::kNonEmpty);
  Reader coefficients = reader.Required("coefficients");
  coefficients.ReadNumbers(&svm->coefficients, Length::kNonEmpty);
  coefficients.Check(svm->coefficients.size() == svm->support_vectors.size(),
                     Entries(svm->coefficients.size()) + " but support_vectors has " +
                         std::to_string(svm->support_vectors.size()) + " rows");
  reader.Field("intercept").ReadNumber(&svm->intercept);
  reader.Required("gamma").ReadNumber(&svm->gamma, kPositive);
}

void DecodeLayer(const Reader& reader, LayerSpec* layer) {
  if (!reader.StrictObject({"weights", "bias", "activation"})) return;
  reader.Required("weights").ReadMatrix(&layer->weights, Length::kNonEmpty);
  Reader bias = reader.Required("bias");
  bias.ReadNumbers(&layer->bias, Length::kNonEmpty);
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
  layers.ReadArray(&mlp->layers, Length::kNonEmpty, DecodeLayer);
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
  reader.Required("scenarios").ReadMatrix(&request->scenarios, Length::kNonEmpty);
  reader.Required("method").Decode(&request->method, DecodeMethodSpec);
  // Optional: a linear constraint's answer (b_tightened) needs no points.
  reader.Field("points").ReadMatrix(&request->points, Length::kAny);
}

void DecodeCertificate(const Reader& reader, KernelCertificateModel* certificate) {
  if (!reader.StrictObject({"f0", "alpha", "bandwidth", "support_points", "rkhs_norm"})) return;
  reader.Required("f0").ReadNumber(&certificate->f0);
  reader.Required("alpha").ReadNumbers(&certificate->alpha, Length::kAny);
  reader.Required("bandwidth").ReadNumber(&certificate->bandwidth);
  reader.Required("support_points").ReadMatrix(&certificate->support_points, Length::kAny);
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
  reader.Required("x").ReadNumbers(&point->x, Length::kAny);
  reader.Required("scenario_value").ReadNumber(&point->scenario_value);
  reader.Required("regularizer").ReadNumber(&point->regularizer);
  reader.Required("robust_value").ReadNumber(&point->robust_value);
  reader.Required("satisfied").ReadBoolean(&point->satisfied);
  reader.Required("argmax_scenario").ReadInteger(&point->argmax_scenario, kNonNegativeInteger);
  reader.Required("gradient").ReadNumbers(&point->gradient, Length::kAny);
  reader.Field("certificate").Decode(&point->certificate, DecodeCertificate);
  ReadSolveStatus(reader.Field("status"), &point->status);
}

void DecodeLinearTightening(const Reader& reader, LinearTightening* linear) {
  if (!reader.StrictObject({"a", "b_tightened", "status"})) return;
  reader.Required("a").ReadNumbers(&linear->a, Length::kAny);
  reader.Required("b_tightened").ReadNumber(&linear->b_tightened);
  ReadSolveStatus(reader.Field("status"), &linear->status);
}

void DecodeTightenResult(const Reader& reader, TightenResponse* response) {
  if (!reader.StrictObject({"method", "epsilon", "scenario_count", "linear", "points"})) return;
  reader.Required("method").Decode(&response->method, DecodeMethodSpec);
  reader.Required("epsilon").ReadNumber(&response->epsilon);
  reader.Required("scenario_count").ReadInteger(&response->scenario_count, kNonNegativeInteger);
  reader.Field("linear").Decode(&response->linear, DecodeLinearTightening);
  reader.Required("points").ReadArray(&response->points, Length::kAny, DecodeTightenPoint);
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
    field.ReadNumbers(vector, Length::kAny);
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
  hessian.ReadMatrix(&quadratic->H, Length::kNonEmpty);
  if (reader.failed()) return;
  size_t size = quadratic->H.size();
  hessian.Check(quadratic->H[0].size() == size, "must be square, is " + std::to_string(size) +
                                                    " x " + std::to_string(quadratic->H[0].size()));
  Reader linear = reader.Field("c");
  linear.ReadNumbers(&quadratic->c, Length::kNonEmpty);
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
  reader.Field("scenarios").ReadMatrix(&constraint->scenarios, Length::kNonEmpty);
  reader.Field("variables").ReadArray(&constraint->variables, Length::kAny,
                                      [](const Reader& entry, int* index) {
                                        entry.ReadInteger(index, kNonNegativeInteger);
                                      });
  reader.Field("equality").ReadBoolean(&constraint->equality);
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
  if (!reader.StrictObject({"tolerance", "max_iterations", "time_limit_s", "print_level"})) return;
  reader.Field("tolerance").ReadNumber(&options->tolerance, kPositive);
  reader.Field("max_iterations").ReadInteger(&options->max_iterations, kNonNegativeInteger);
  reader.Field("time_limit_s").ReadNumber(&options->time_limit_s, kPositive);
  reader.Field("print_level").ReadInteger(&options->print_level, IntegerRange{0, 12});  // Ipopt's
}

void DecodeSolve(const Reader& reader, SolveRequest* request) {
  if (!reader.StrictObject({"variables", "objective", "constraints", "options"})) return;
  reader.Required("variables").Decode(&request->variables, DecodeVariables);
  reader.Required("objective").Decode(&request->objective, DecodeObjective);
  reader.Field("constraints").ReadArray(&request->constraints, Length::kAny, DecodeProgramConstraint);
  reader.Field("options").Decode(&request->options, DecodeOptions);
}

void DecodeConstraintReport(const Reader& reader, ConstraintReport* report) {
  if (!reader.StrictObject({"robust_value", "slack", "satisfied"})) return;
  reader.Required("robust_value").ReadNumber(&report->robust_value);
  reader.Required("slack").ReadNumber(&report->slack);
  reader.Required("satisfied").ReadBoolean(&report->satisfied);
}

void DecodeSolveResult(const Reader& reader, SolveResponse* response) {
  if (!reader.StrictObject(
          {"status", "x", "objective", "constraints", "iterations", "solve_time_ms"})) {
    return;
  }
  reader.Required("status").ReadEnum(
      &response->status, {"optimal", "infeasible", "iteration_limit", "time_limit", "numerical_error", "cancelled"});
  reader.Required("x").ReadNumbers(&response->x, Length::kAny);
  reader.Required("objective").ReadNumber(&response->objective);
  reader.Required("constraints").ReadArray(&response->constraints, Length::kAny,
                                           DecodeConstraintReport);
  reader.Required("iterations").ReadInteger(&response->iterations, kNonNegativeInteger);
  reader.Required("solve_time_ms").ReadNumber(&response->solve_time_ms);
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
    field.ReadMatrix(sample, Length::kNonEmpty);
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

void DecodeRadius(const Reader& reader, RadiusRequest* request) {
  if (!reader.StrictObject({"n", "alpha", "kernel_bound", "shift"})) return;
  reader.Required("n").ReadInteger(&request->n, kPositiveInteger);
  reader.Required("alpha").ReadNumber(&request->alpha, kOpenUnitInterval);
  reader.Field("kernel_bound").ReadNumber(&request->kernel_bound, kPositive);
  reader.Field("shift").Decode(&request->shift, DecodeShift);
}

void DecodeRadiusResult(const Reader& reader, RadiusResponse* response) {
  if (!reader.StrictObject({"epsilon", "concentration", "shift_mmd"})) return;
  reader.Required("epsilon").ReadNumber(&response->epsilon);
  reader.Required("concentration").ReadNumber(&response->concentration);
  reader.Required("shift_mmd").ReadNumber(&response->shift_mmd);
}

// ---- encoding helpers --------------------------------------------------------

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
                       {"options", json::object({{"tolerance", options.tolerance},
                                                 {"max_iterations", options.max_iterations},
                                                 {"time_limit_s", options.time_limit_s},
                                                 {"print_level", options.print_level}})}});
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

json Encode(const RadiusRequest& request) {
  json out = json::object(
      {{"n", request.n}, {"alpha", request.alpha}, {"kernel_bound", request.kernel_bound}});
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
                       {"solve_time_ms", response.solve_time_ms}});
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
  return json::object({{"epsilon", response.epsilon},
                       {"concentration", response.concentration},
                       {"shift_mmd", response.shift_mmd}});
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
