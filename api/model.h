#pragma once

// The request/response model shared by every transport. Plain data: no
// validation beyond what the codecs check for shape, no behaviour. The JSON
// codec (json_codec.h) and, later, the DDS IDL map onto these structs.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace drc::api {

using Vector = std::vector<double>;
/// Row-major matrix: rows are samples (scenarios) or matrix rows.
using Matrix = std::vector<std::vector<double>>;

/// {"type":"linear","a":[..],"g":[..],"b":3}; `g` empty means "same as a".
struct LinearSpec {
  Vector a;
  Vector g;
  double b = 0;
};
/// {"type":"expression","expr":"..."} over x1..xn and xi1..xim.
struct ExpressionSpec {
  std::string expr;
};
/// {"type":"svm",...}: sum_l c_l exp(-gamma ||s_l - s||^2) + intercept, s = x + xi.
struct SvmSpec {
  Matrix support_vectors;
  Vector coefficients;
  double intercept = 0;
  double gamma = 1;
};
/// One dense layer: out = act(W in + bias); W is rows = outputs.
struct LayerSpec {
  Matrix weights;
  Vector bias;
  std::string activation = "identity";  ///< tanh|relu|softplus|sigmoid|identity
};
/// {"type":"mlp","layers":[..]}: network of s = x + xi with scalar output.
struct MlpSpec {
  std::vector<LayerSpec> layers;
};
using ConstraintSpec = std::variant<LinearSpec, ExpressionSpec, SvmSpec, MlpSpec>;

/// Support-point grid for the kernel method.
struct GridSpec {
  int points_per_dim = 7;
  double margin = 1.0;
};
/// {"name":"scenario|gradient|kernel|rkhs_norm","epsilon":..,...}
struct MethodSpec {
  std::string name = "scenario";
  double epsilon = 0;                ///< radius; ignored by "scenario"
  std::optional<double> bandwidth;   ///< kernel only; median heuristic if absent
  GridSpec grid;                     ///< kernel only
};

// ---- tighten ---------------------------------------------------------------
struct TightenRequest {
  ConstraintSpec constraint;
  Matrix scenarios;  ///< N x m
  MethodSpec method;
  Matrix points;     ///< decisions x at which to evaluate, each length n
};
struct KernelCertificateModel {
  double f0 = 0;
  Vector alpha;           ///< over the scenarios, in their order
  double bandwidth = 0;
  Matrix support_points;
  double rkhs_norm = 0;
};
struct TightenPoint {
  Vector x;
  double scenario_value = 0;  ///< max_j C(x, xi_j)
  double regularizer = 0;     ///< robust_value - scenario_value
  double robust_value = 0;    ///< g(x)
  bool satisfied = false;     ///< robust_value <= 0
  int argmax_scenario = 0;    ///< j attaining scenario_value (0-based)
  Vector gradient;            ///< d g / d x
  std::optional<KernelCertificateModel> certificate;  ///< kernel only
  /// Kernel only: how the majorant solve ended (a SolveStatus name). Not
  /// "optimal": the values are the constant majorant's, a conservative bound.
  std::optional<std::string> status;
};
struct LinearTightening {
  Vector a;
  double b_tightened = 0;  ///< a.x <= b_tightened
  /// Kernel only: as TightenPoint::status, for the solve at x = 0.
  std::optional<std::string> status;
};
struct TightenResponse {
  MethodSpec method;
  double epsilon = 0;
  int scenario_count = 0;
  std::optional<LinearTightening> linear;  ///< linear constraints only
  std::vector<TightenPoint> points;
};

// ---- solve -----------------------------------------------------------------
struct VariablesSpec {
  int dimension = 0;
  Vector lower;    ///< empty: -inf; else length dimension
  Vector upper;    ///< empty: +inf
  Vector initial;  ///< empty: zeros clipped to bounds
};
struct QuadraticObjective {
  Matrix H;  ///< objective 0.5 x'Hx + c'x + constant
  Vector c;
  double constant = 0;
};
struct ObjectiveSpec {
  std::optional<std::string> expr;           ///< expression over x1..xn
  std::optional<QuadraticObjective> quadratic;
};
/// One constraint of a solve. With scenarios it is robust (method applies);
/// without, it is plain: C(x) <= 0, or == 0 with `equality`.
struct ProgramConstraintSpec {
  ConstraintSpec constraint;
  Matrix scenarios;
  MethodSpec method;
  /// Which decision variables (0-based) the constraint's x1..xk refer to;
  /// empty means all, in order.
  std::vector<int> variables;
  bool equality = false;
};
/// The "options" of a solve and of a controller's steps.
struct SolveOptionsSpec {
  double tolerance = 1e-8;
  int max_iterations = 3000;
  double time_limit_s = 10;
  int print_level = 0;
  std::string solver = "auto";   ///< auto|sqp|ipopt: the backend (auto: the SQP, Ipopt when it fails)
  int real_time_iterations = 0;  ///< 0..100; > 0: that many SQP iterations per solve
};
struct SolveRequest {
  VariablesSpec variables;
  ObjectiveSpec objective;
  std::vector<ProgramConstraintSpec> constraints;
  SolveOptionsSpec options;
};
struct ConstraintReport {
  double robust_value = 0;
  double slack = 0;  ///< -robust_value
  bool satisfied = false;
};
struct SolveResponse {
  std::string status;  ///< optimal|infeasible|iteration_limit|time_limit|numerical_error
  Vector x;
  double objective = 0;
  std::vector<ConstraintReport> constraints;
  int iterations = 0;           ///< the answering backend's
  double solve_time_ms = 0;
  std::string solver = "ipopt";  ///< sqp|ipopt: the backend that answered
  double kkt_residual = 0;       ///< the KKT residual it reached; NaN travels as null
};

// ---- statistics ------------------------------------------------------------
struct ScenarioCountRequest {
  double level = 0.85;  ///< p
  double beta = 0.15;
  int dimension = 2;    ///< d
};
struct ScenarioCountResponse {
  double simplified_bound = 0;
  int simplified = 0;
  int exact = 0;
};
struct MmdRequest {
  Matrix x;
  Matrix y;
  std::optional<double> bandwidth;
};
struct MmdResponse {
  double mmd2_unbiased = 0;
  double mmd = 0;
  double bandwidth = 0;
};
struct ShiftSpec {
  Matrix train;
  Matrix test;
  std::optional<double> bandwidth;
};
/// The MMD-ball radius around P_N: Lemma 1's bound ("lemma1", from n and
/// kernel_bound alone) or the bootstrap quantile of the MMD ("bootstrap",
/// from the samples themselves), each plus MMD_hat(train, test) with a shift.
/// The members after `shift` have initializers so that the positional
/// aggregates {n, alpha, kernel_bound, shift} written before them stay free
/// of -Wmissing-field-initializers; the same holds for the answer.
struct RadiusRequest {
  int n = 0;                ///< N; for "bootstrap" the row count of `samples`
  double alpha = 0.05;      ///< the level: the radius holds with probability about 1 - alpha
  double kernel_bound = 1;  ///< C = sup k(x, x); "lemma1" only
  std::optional<ShiftSpec> shift;
  std::string method = "lemma1";                   ///< lemma1|bootstrap
  Matrix samples = {};                             ///< "bootstrap": N rows (2 to 5000) of 1 to 64 numbers
  int resamples = 200;                             ///< "bootstrap": B, 1 to 100000
  std::optional<double> bandwidth = std::nullopt;  ///< "bootstrap": sigma; absent: median heuristic
  std::uint64_t seed = 1;                          ///< "bootstrap": of the resampling draws
};
struct RadiusResponse {
  double epsilon = 0;
  double concentration = 0;  ///< Lemma 1 term, or the bootstrap quantile
  double shift_mmd = 0;      ///< 0 without shift
  std::string method = "lemma1";                   ///< lemma1|bootstrap: whose concentration
  std::optional<int> resamples = std::nullopt;     ///< "bootstrap" only: B
  std::optional<double> bandwidth = std::nullopt;  ///< "bootstrap" only: the sigma of its MMDs
};

}  // namespace drc::api
