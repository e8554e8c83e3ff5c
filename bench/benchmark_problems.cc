#include "bench/benchmark_problems.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"

namespace drc::bench {
namespace {

constexpr int kHorizon = 10;
constexpr int kStates = 2;

int InputIndex(int i) { return i; }
int StateIndex(int i, int component) { return kHorizon + kStates * (i - 1) + component; }

}  // namespace

std::string DefaultBenchmarkPath() { return std::string(DRC_BENCH_DATA_DIR) + "/p-exp-scenarios.json"; }

StatusOr<BenchmarkData> LoadBenchmarkData(const std::string& path) {
  std::ifstream file(path);
  if (!file) return Status(StatusCode::kNotFound, "cannot open " + path);
  const nlohmann::json json = nlohmann::json::parse(file, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded() || !json.contains("scenarios") || !json.contains("P_dare") || !json.contains("box_z2")) {
    return Status::Invalid("", path + " is not the benchmark file");
  }
  BenchmarkData data;
  const auto& scenarios = json["scenarios"];
  data.scenarios.resize(static_cast<Eigen::Index>(scenarios.size()), kStates);
  for (size_t j = 0; j < scenarios.size(); ++j) {
    for (int k = 0; k < kStates; ++k) data.scenarios(static_cast<Eigen::Index>(j), k) = scenarios[j][k].get<double>();
  }
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) data.dare_p(r, c) = json["P_dare"][r][c].get<double>();
  }
  data.box_lower = json["box_z2"][0].get<double>();
  data.box_upper = json["box_z2"][1].get<double>();
  return data;
}

StatusOr<ScenarioProgram> BuildBenchmarkProgram(const BenchmarkData& data, BenchmarkConstraint constraint,
                                                const RobustMethod& method) {
  const int n = kHorizon + kStates * kHorizon;
  ScenarioProgram program(n);
  const Eigen::Matrix2d a = (Eigen::Matrix2d() << 1, 1, 0, 1).finished();
  const Eigen::Vector2d b(0.5, 1.0);
  const Eigen::Vector2d z0(10, 0);

  Eigen::VectorXd lower = Eigen::VectorXd::Constant(n, -std::numeric_limits<double>::infinity());
  Eigen::VectorXd upper = -lower;
  lower.head(kHorizon).setConstant(-10);
  upper.head(kHorizon).setConstant(10);
  DRC_RETURN_IF_ERROR(program.SetBounds(lower, upper));

  // 0.5 w'Hw: H = 2 blockdiag(R, ..., Q, ..., P) and constant z0'Qz0.
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < kHorizon; ++i) hessian(InputIndex(i), InputIndex(i)) = 2;
  for (int i = 1; i <= kHorizon; ++i) {
    const Eigen::Matrix2d weight = i < kHorizon ? Eigen::Matrix2d::Identity() : data.dare_p;
    hessian.block<2, 2>(StateIndex(i, 0), StateIndex(i, 0)) = 2 * weight;
  }
  DRC_RETURN_IF_ERROR(program.SetQuadraticObjective(hessian, Eigen::VectorXd::Zero(n), z0.squaredNorm()));

  // Dynamics z_{i+1} = A z_i + B v_i as equalities; z_0 is a constant.
  for (int i = 0; i < kHorizon; ++i) {
    for (int r = 0; r < kStates; ++r) {
      std::vector<int> variables = {StateIndex(i + 1, r), InputIndex(i)};
      std::vector<double> coefficients = {1, -b[r]};
      double rhs = 0;
      if (i == 0) {
        rhs = a.row(r).dot(z0);
      } else {
        for (int c = 0; c < kStates; ++c) {
          if (a(r, c) == 0) continue;
          variables.push_back(StateIndex(i, c));
          coefficients.push_back(-a(r, c));
        }
      }
      auto dynamics = LinearConstraint::CreatePlain(
          Eigen::Map<Eigen::VectorXd>(coefficients.data(), static_cast<Eigen::Index>(coefficients.size())), rhs);
      if (!dynamics.ok()) return dynamics.status();
      DRC_RETURN_IF_ERROR(program.AddPlainConstraint(std::move(*dynamics), variables, /*equality=*/true));
    }
  }

  std::vector<std::shared_ptr<const UncertainConstraint>> constraints;
  if (constraint == BenchmarkConstraint::kExp) {
    auto exp_constraint = ExpressionConstraint::Create("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
    if (!exp_constraint.ok()) return exp_constraint.status();
    constraints.push_back(std::move(*exp_constraint));
  } else {
    // |x2 + xi2| - 3 <= 0 is the pair +-(x2 + xi2) - 3 <= 0.
    for (double sign : {1.0, -1.0}) {
      auto half = LinearConstraint::Create(Eigen::Vector2d(0, sign), Eigen::Vector2d(0, sign), 3);
      if (!half.ok()) return half.status();
      constraints.push_back(std::move(*half));
    }
  }
  for (const auto& uncertain : constraints) {
    StatusOr<RobustCounterpart> counterpart = RobustCounterpart::Create(uncertain, data.scenarios, method);
    if (!counterpart.ok()) return counterpart.status();
    for (int i = 1; i <= kHorizon; ++i) {
      DRC_RETURN_IF_ERROR(program.AddRobustConstraint(*counterpart, {StateIndex(i, 0), StateIndex(i, 1)}));
    }
  }
  return program;
}

}  // namespace drc::bench
