#include "api/controller_checks.h"

#include <string>
#include <variant>

#include <Eigen/Dense>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/mpc/lti_system.h"
#include "solvers/mpc/scenario_count_choice.h"
#include "solvers/robust/robust_method.h"

namespace drc::api {
namespace {

// The decoders guarantee non-ragged, non-empty rows; an empty matrix stays 0 x 0.
Eigen::MatrixXd ToMatrix(const Matrix& rows) {
  const Eigen::Index columns = rows.empty() ? 0 : static_cast<Eigen::Index>(rows[0].size());
  Eigen::MatrixXd matrix(static_cast<Eigen::Index>(rows.size()), columns);
  for (Eigen::Index r = 0; r < matrix.rows(); ++r) {
    for (Eigen::Index c = 0; c < columns; ++c) matrix(r, c) = rows[static_cast<size_t>(r)][static_cast<size_t>(c)];
  }
  return matrix;
}

size_t Columns(const Matrix& matrix) { return matrix.empty() ? 0 : matrix[0].size(); }

std::string Entries(size_t count) { return "has " + std::to_string(count) + " entries"; }

// A matrix whose rows must have `width` entries; reported at its row 0.
Status CheckWidth(const Matrix& matrix, size_t width, const std::string& field, const std::string& why) {
  if (matrix.empty() || Columns(matrix) == width) return Status();
  return Status::Invalid(field + "/0", Entries(Columns(matrix)) + " but " + why);
}

Status CheckSquare(const Matrix& matrix, size_t size, const std::string& field, const std::string& why) {
  if (matrix.size() == size && Columns(matrix) == size) return Status();
  return Status::Invalid(field, "is " + std::to_string(matrix.size()) + " x " + std::to_string(Columns(matrix)) +
                                    " but " + why);
}

// The noise for n states; `prefix` is "" for the body's, "/plant" for the plant's.
Status CheckNoise(const NoiseSpec& noise, size_t n, const std::string& prefix) {
  const std::string states = "the system has " + std::to_string(n) + " states";
  NoiseModel model;
  if (const auto* gaussian = std::get_if<GaussianNoiseSpec>(&noise)) {
    DRC_RETURN_IF_ERROR(CheckSquare(gaussian->covariance, n, prefix + "/noise/covariance", states));
    model = NoiseModel::Gaussian(ToMatrix(gaussian->covariance));
  } else {
    const Matrix& samples = std::get<BootstrapNoiseSpec>(noise).samples;
    DRC_RETURN_IF_ERROR(CheckWidth(samples, n, prefix + "/noise/samples", states));
    model = NoiseModel::Bootstrap(ToMatrix(samples));
  }
  return model.Validate(static_cast<int>(n)).WithFieldPrefix(prefix);
}

// x and xi of a state constraint both have the state dimension n.
Status CheckStateConstraint(const ConstraintSpec& spec, size_t n, const std::string& pointer) {
  const std::string states = "x and xi have " + std::to_string(n) + " entries (the states)";
  if (const auto* linear = std::get_if<LinearSpec>(&spec)) {
    if (linear->a.size() != n) return Status::Invalid(pointer + "/a", Entries(linear->a.size()) + " but " + states);
    if (!linear->g.empty() && linear->g.size() != n) {
      return Status::Invalid(pointer + "/g", Entries(linear->g.size()) + " but " + states);
    }
    return Status();
  }
  if (const auto* expression = std::get_if<ExpressionSpec>(&spec)) {
    const int size = static_cast<int>(n);
    return ExpressionConstraint::Create(expression->expr, size, size).status().WithFieldPrefix(pointer + "/expr");
  }
  // svm and mlp act on s = x + xi.
  if (const auto* svm = std::get_if<SvmSpec>(&spec)) {
    return CheckWidth(svm->support_vectors, n, pointer + "/support_vectors", states);
  }
  const auto& mlp = std::get<MlpSpec>(spec);
  if (mlp.layers.empty()) return Status();
  return CheckWidth(mlp.layers[0].weights, n, pointer + "/layers/0/weights", states);
}

Status CheckMethod(const MethodSpec& spec, size_t n, const std::string& pointer) {
  StatusOr<RobustMethod> method = BuildRobustMethod(spec, pointer);
  if (!method.ok()) return method.status();
  return method->Validate(static_cast<int>(n)).WithFieldPrefix(pointer);
}

}  // namespace

Status CheckControllerBody(const ControllerBodySpec& body) {
  DRC_RETURN_IF_ERROR(ValidateLtiSystem(LtiSystem{ToMatrix(body.system.A), ToMatrix(body.system.B)}));
  const size_t n = body.system.A.size();
  const size_t m = Columns(body.system.B);
  // B's columns define m, so a B whose width disagrees with R is reported at
  // B when R is square (the usual mistake is a missing column), at R otherwise.
  const Matrix& R = body.cost.R;
  if (R.size() == Columns(R) && R.size() != m) {
    return Status::Invalid("/system/B/0", Entries(m) + " but R is " + std::to_string(R.size()) + " x " +
                                              std::to_string(R.size()) + " (one column per input)");
  }
  DRC_RETURN_IF_ERROR(CheckSquare(body.cost.Q, n, "/cost/Q", "the system has " + std::to_string(n) + " states"));
  DRC_RETURN_IF_ERROR(CheckSquare(R, m, "/cost/R", "B has " + std::to_string(m) + " columns (inputs)"));
  DRC_RETURN_IF_ERROR(ValidateCost(QuadraticCost{ToMatrix(body.cost.Q), ToMatrix(R)}, static_cast<int>(n),
                                   static_cast<int>(m)));
  if (body.initial_state.size() != n) {
    return Status::Invalid("/initial_state", Entries(body.initial_state.size()) + " but the system has " +
                                                 std::to_string(n) + " states");
  }
  if (body.input_bounds) {
    for (auto [name, bound] : {std::pair{"lower", &body.input_bounds->lower},
                               std::pair{"upper", &body.input_bounds->upper}}) {
      if (!bound->empty() && bound->size() != m) {
        return Status::Invalid(std::string("/input_bounds/") + name,
                               Entries(bound->size()) + " but B has " + std::to_string(m) + " columns (inputs)");
      }
    }
  }
  DRC_RETURN_IF_ERROR(CheckNoise(body.noise, n, ""));
  if (const auto* samples = std::get_if<ScenarioSamplesSpec>(&body.scenarios)) {
    DRC_RETURN_IF_ERROR(CheckWidth(samples->error_samples, n, "/scenarios/error_samples",
                                   "the system has " + std::to_string(n) + " states"));
  }
  for (size_t i = 0; i < body.constraints.size(); ++i) {
    const std::string pointer = "/constraints/" + std::to_string(i);
    DRC_RETURN_IF_ERROR(CheckStateConstraint(body.constraints[i].constraint, n, pointer + "/constraint"));
    DRC_RETURN_IF_ERROR(CheckMethod(body.constraints[i].method, n, pointer + "/method"));
  }
  return Status();
}

StatusOr<RobustMethod> BuildRobustMethod(const MethodSpec& spec, const std::string& pointer) {
  StatusOr<RobustMethodKind> kind = ParseRobustMethodName(spec.name);
  if (!kind.ok()) return kind.status().WithFieldPrefix(pointer);
  RobustMethod method;
  method.kind = *kind;
  method.epsilon = spec.epsilon;
  method.bandwidth = spec.bandwidth;
  method.grid.points_per_dim = spec.grid.points_per_dim;
  method.grid.margin = spec.grid.margin;
  return method;
}

StatusOr<int> ScenarioCountFor(const ScenarioSourceSpec& scenarios, int state_dimension) {
  if (const auto* samples = std::get_if<ScenarioSamplesSpec>(&scenarios)) {
    return static_cast<int>(samples->error_samples.size());
  }
  ScenarioCountChoice choice;
  if (const auto* count = std::get_if<ScenarioCountSpec>(&scenarios)) {
    choice.count = count->count;
  } else {
    const auto& level = std::get<ScenarioLevelSpec>(scenarios);
    choice.level = level.level;
    choice.beta = level.beta;
    choice.bound = level.bound == "exact" ? ScenarioBoundKind::kExact : ScenarioBoundKind::kSimplified;
    choice.dimension = level.dimension;
  }
  return ChooseScenarioCount(choice, state_dimension);
}

Status CheckPlant(const PlantSpec& plant, const ControllerBodySpec& body) {
  const size_t n = body.system.A.size();
  const size_t m = Columns(body.system.B);
  if (!plant.mismatch_pattern.empty()) {
    DRC_RETURN_IF_ERROR(CheckSquare(plant.mismatch_pattern, n, "/plant/mismatch_pattern",
                                    "the system has " + std::to_string(n) + " states"));
  }
  if (!plant.B.empty()) {
    if (plant.B.size() != n) {
      return Status::Invalid("/plant/B", "has " + std::to_string(plant.B.size()) + " rows but the system has " +
                                             std::to_string(n) + " states");
    }
    DRC_RETURN_IF_ERROR(CheckWidth(plant.B, m, "/plant/B", "the model's B has " + std::to_string(m) + " columns"));
  }
  if (plant.noise) DRC_RETURN_IF_ERROR(CheckNoise(*plant.noise, n, "/plant"));
  return Status();
}

}  // namespace drc::api
