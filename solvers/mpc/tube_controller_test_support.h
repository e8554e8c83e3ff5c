#pragma once

// What the tube controller tests share: the P-exp scenarios (read without a
// JSON library), the paper's double integrator with P-exp's or P-box's
// constraint, and the two backends named for TEST_P.

#include <cctype>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/mpc/tube_controller.h"

namespace drc::testing_support {

// Standard normals by the Box-Muller transform of the engine's raw output:
// a generator independent of the Marsaglia polar method the code under test
// uses (for plants' disturbances and samples of known laws in tests).
class BoxMuller {
 public:
  explicit BoxMuller(std::uint64_t seed) : engine_(seed) {}

  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    // u1 in (0, 1) (the + 0.5 keeps log away from 0), u2 in [0, 1).
    const double u1 = (static_cast<double>(engine_() >> 11) + 0.5) * 0x1p-53;
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1p-53;
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * std::numbers::pi * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0;
  bool has_spare_ = false;
};


/// The shared P-exp scenarios: the numbers of bench/data's "scenarios"
/// array in order, 34 x 2.
inline Eigen::MatrixXd SharedScenarios() {
  std::ifstream file(std::string(DRC_BENCH_DATA_DIR) + "/p-exp-scenarios.json");
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const size_t begin = text.find("\"scenarios\"");
  const size_t end = text.find("\"P_dare\"");
  std::vector<double> numbers;
  for (size_t i = begin; i < end;) {
    if (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '-') {
      size_t used = 0;
      numbers.push_back(std::stod(text.substr(i), &used));
      i += used;
    } else {
      ++i;
    }
  }
  Eigen::MatrixXd scenarios(static_cast<Eigen::Index>(numbers.size() / 2), 2);
  for (Eigen::Index j = 0; j < scenarios.rows(); ++j) scenarios.row(j) << numbers[2 * j], numbers[2 * j + 1];
  return scenarios;
}

/// The double integrator (Q = I, R = 1, horizon 10, x0 = (10, 0)) with
/// P-exp's C_exp = -5 + exp(0.1 (x1 + xi1)) - x2 - xi2, no input bounds,
/// KKT tolerance 1e-10, the backend left at its default.
inline TubeControllerSpec DoubleIntegrator(RobustMethod method) {
  TubeControllerSpec spec;
  spec.system.A = (Eigen::Matrix2d() << 1, 1, 0, 1).finished();
  spec.system.B = Eigen::Vector2d(0.5, 1);
  spec.cost.Q = Eigen::Matrix2d::Identity();
  spec.cost.R = Eigen::MatrixXd::Identity(1, 1);
  spec.horizon = 10;
  auto constraint = ExpressionConstraint::Create("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
  EXPECT_TRUE(constraint.ok());
  spec.constraints.push_back({std::move(*constraint), method});
  spec.initial_state = Eigen::Vector2d(10, 0);
  spec.options.tolerance = 1e-10;
  return spec;
}

/// P-box's constraint |x2 + xi2| <= 3 as its two linear halves (as
/// bench/step_benchmark.cc builds it), replacing the spec's constraints.
inline void UseBoxConstraint(const RobustMethod& method, TubeControllerSpec* spec) {
  spec->constraints.clear();
  for (double sign : {1.0, -1.0}) {
    auto half = LinearConstraint::Create(Eigen::Vector2d(0, sign), Eigen::Vector2d(0, sign), 3);
    EXPECT_TRUE(half.ok());
    spec->constraints.push_back({std::move(*half), method});
  }
}

inline RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
}

/// The backends a TEST_P runs on, explicitly (never kAuto: its fallback to
/// Ipopt would hide an SQP failure), with the name ControlStep::solver says.
struct Backend {
  SolverChoice choice;
  const char* name;
};
inline const Backend kSqpBackend{SolverChoice::kSqp, "sqp"};
inline const Backend kIpoptBackend{SolverChoice::kIpopt, "ipopt"};
/// Names the parameter in test listings (ctest's "# GetParam() = ...").
inline void PrintTo(const Backend& backend, std::ostream* out) { *out << backend.name; }
inline std::string BackendName(const ::testing::TestParamInfo<Backend>& info) { return info.param.name; }

}  // namespace drc::testing_support
