#include "operations/request_builder.h"

#include <algorithm>

#include "api/controller_checks.h"
#include "solvers/constraints/expression.h"
#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/constraints/mlp_constraint.h"
#include "solvers/constraints/svm_constraint.h"

namespace drc::operations {
namespace {

std::string Count(int value, const char* noun) { return std::to_string(value) + " " + noun; }

template <typename T>
StatusOr<std::shared_ptr<const UncertainConstraint>> Shared(StatusOr<std::unique_ptr<T>> built,
                                                            const std::string& pointer) {
  if (!built.ok()) return built.status().WithFieldPrefix(pointer);
  return std::shared_ptr<const UncertainConstraint>(std::move(*built));
}

// svm and mlp constraints act on s = x + xi, so x, xi and the model's input
// share one dimension.
Status CheckSummedInput(int input, int num_decision, int num_uncertain, const std::string& pointer) {
  if (num_decision != input) {
    return Status::Invalid(pointer, "the model takes " + Count(input, "inputs") + " but x has " +
                                        Count(num_decision, "entries"));
  }
  if (num_uncertain != input) {
    return Status::Invalid(pointer, "the model takes " + Count(input, "inputs") + " but the scenarios have " +
                                        Count(num_uncertain, "entries"));
  }
  return Status();
}

}  // namespace

Eigen::MatrixXd ToEigen(const api::Matrix& rows, int columns) {
  const Eigen::Index cols = rows.empty() ? columns : static_cast<Eigen::Index>(rows[0].size());
  Eigen::MatrixXd matrix(static_cast<Eigen::Index>(rows.size()), cols);
  for (size_t r = 0; r < rows.size(); ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) matrix(static_cast<Eigen::Index>(r), c) = rows[r][static_cast<size_t>(c)];
  }
  return matrix;
}

Eigen::VectorXd ToEigen(const api::Vector& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

api::Matrix FromEigen(const Eigen::MatrixXd& matrix) {
  api::Matrix rows(static_cast<size_t>(matrix.rows()));
  for (Eigen::Index r = 0; r < matrix.rows(); ++r) rows[static_cast<size_t>(r)] = FromEigen(Eigen::VectorXd(matrix.row(r).transpose()));
  return rows;
}

api::Vector FromEigen(const Eigen::VectorXd& vector) { return api::Vector(vector.data(), vector.data() + vector.size()); }

int ImpliedDecisionDimension(const api::ConstraintSpec& spec) {
  if (const auto* linear = std::get_if<api::LinearSpec>(&spec)) return static_cast<int>(linear->a.size());
  if (const auto* svm = std::get_if<api::SvmSpec>(&spec)) {
    return svm->support_vectors.empty() ? 0 : static_cast<int>(svm->support_vectors[0].size());
  }
  if (const auto* mlp = std::get_if<api::MlpSpec>(&spec)) {
    return mlp->layers.empty() || mlp->layers[0].weights.empty() ? 0
                                                                  : static_cast<int>(mlp->layers[0].weights[0].size());
  }
  // An expression names its variables; compile with generous sizes to learn them.
  const auto& expression = std::get<api::ExpressionSpec>(spec);
  StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(expression.expr, 1 << 20, 1 << 20);
  return compiled.ok() ? std::max(1, compiled->max_x_index()) : 1;
}

StatusOr<std::shared_ptr<const UncertainConstraint>> BuildConstraint(const api::ConstraintSpec& spec,
                                                                     int num_decision, int num_uncertain,
                                                                     const std::string& pointer) {
  if (const auto* linear = std::get_if<api::LinearSpec>(&spec)) {
    if (static_cast<int>(linear->a.size()) != num_decision) {
      return Status::Invalid(pointer + "/a", "has " + Count(static_cast<int>(linear->a.size()), "entries") +
                                                 " but x has " + Count(num_decision, "entries"));
    }
    if (num_uncertain == 0 && linear->g.empty()) {
      return Shared(LinearConstraint::CreatePlain(ToEigen(linear->a), linear->b), pointer);
    }
    const int g_size = linear->g.empty() ? num_decision : static_cast<int>(linear->g.size());
    if (g_size != num_uncertain) {
      return Status::Invalid(pointer + (linear->g.empty() ? "/a" : "/g"),
                             "multiplies xi, which has " + Count(num_uncertain, "entries") + ", but has " +
                                 Count(g_size, "entries"));
    }
    return Shared(LinearConstraint::Create(ToEigen(linear->a), ToEigen(linear->g), linear->b), pointer);
  }
  if (const auto* expression = std::get_if<api::ExpressionSpec>(&spec)) {
    StatusOr<std::unique_ptr<ExpressionConstraint>> built =
        ExpressionConstraint::Create(expression->expr, num_decision, num_uncertain);
    if (!built.ok()) return built.status().WithFieldPrefix(pointer + "/expr");
    return std::shared_ptr<const UncertainConstraint>(std::move(*built));
  }
  if (const auto* svm = std::get_if<api::SvmSpec>(&spec)) {
    const int input = svm->support_vectors.empty() ? 0 : static_cast<int>(svm->support_vectors[0].size());
    DRC_RETURN_IF_ERROR(CheckSummedInput(input, num_decision, num_uncertain, pointer + "/support_vectors"));
    return Shared(SvmConstraint::Create(ToEigen(svm->support_vectors), ToEigen(svm->coefficients), svm->intercept,
                                        svm->gamma),
                  pointer);
  }
  const auto& mlp = std::get<api::MlpSpec>(spec);
  std::vector<MlpLayer> layers;
  for (size_t l = 0; l < mlp.layers.size(); ++l) {
    StatusOr<MlpActivation> activation = ParseMlpActivation(mlp.layers[l].activation);
    if (!activation.ok()) {
      return activation.status().WithFieldPrefix(pointer + "/layers/" + std::to_string(l) + "/activation");
    }
    layers.push_back(MlpLayer{ToEigen(mlp.layers[l].weights), ToEigen(mlp.layers[l].bias), *activation});
  }
  const int input = layers.empty() ? 0 : static_cast<int>(layers[0].weights.cols());
  DRC_RETURN_IF_ERROR(CheckSummedInput(input, num_decision, num_uncertain, pointer + "/layers/0/weights"));
  return Shared(MlpConstraint::Create(std::move(layers)), pointer);
}

Status CheckScenarioWidthUsed(const api::ConstraintSpec& spec, int num_uncertain,
                              const std::string& scenarios_pointer) {
  const auto* expression = std::get_if<api::ExpressionSpec>(&spec);
  if (expression == nullptr) return Status();
  StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(expression->expr, 1 << 20, 1 << 20);
  // A syntax error is BuildConstraint's to report, at the expression.
  if (!compiled.ok() || compiled->max_xi_index() >= num_uncertain) return Status();
  const int used = compiled->max_xi_index();
  const std::string uses = used == 0 ? "no xi" : used == 1 ? "only xi1" : "only xi1..xi" + std::to_string(used);
  return Status::Invalid(scenarios_pointer + "/0", "has " + Count(num_uncertain, "entries") +
                                                       " but the expression uses " + uses +
                                                       ": each scenario must have " + std::to_string(used) +
                                                       (used == 1 ? " entry" : " entries"));
}

StatusOr<RobustMethod> BuildMethod(const api::MethodSpec& spec, const std::string& pointer) {
  return api::BuildRobustMethod(spec, pointer);
}

StatusOr<SolverOptions> BuildSolveOptions(const api::SolveOptionsSpec& spec) {
  StatusOr<SolverChoice> solver = ParseSolverChoice(spec.solver);
  if (!solver.ok()) return solver.status().WithFieldPrefix("/options/solver");
  SolverOptions options;
  options.solver = *solver;
  options.real_time_iterations = spec.real_time_iterations;
  options.tolerance = spec.tolerance;
  options.max_iterations = spec.max_iterations;
  options.time_limit_s = spec.time_limit_s;
  options.print_level = spec.print_level;
  return options;
}

}  // namespace drc::operations
