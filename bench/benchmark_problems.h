#pragma once

#include <string>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/program/scenario_program.h"

namespace drc::bench {

/// The benchmark problems' fixed data (bench/data/p-exp-scenarios.json): 34
/// error scenarios drawn once, so every solver that is compared sees the same.
struct BenchmarkData {
  Eigen::MatrixXd scenarios;  ///< 34 x 2 error samples
  Eigen::Matrix2d dare_p;     ///< the DARE terminal weight
  double box_lower = 0;       ///< P-box's tightened bounds on z_i2
  double box_upper = 0;
};

/// Reads `path`; fails with the reason when it is missing or malformed.
StatusOr<BenchmarkData> LoadBenchmarkData(const std::string& path);

/// The path of that file in this checkout (DRC_BENCH_DATA_DIR at build).
std::string DefaultBenchmarkPath();

/// Which scenario constraint every step carries.
enum class BenchmarkConstraint {
  kExp,  ///< C_exp = -5 + exp(0.1 (x1 + xi1)) - x2 - xi2 as an expression
  kBox,  ///< C_lin = |x2 + xi2| - 3 as two linear constraints (closed form)
};

/// The benchmark problems P-exp / P-box: the double integrator, horizon 10,
/// z0 = (10, 0), |v| <= 10, cost sum z'Qz + v'Rv + z_N' P z_N (Q = I, R = 1,
/// z0'Qz0 included), the robust constraint on z_1..z_10 with `method`.
/// Decision layout: v_0..v_9 at 0..9, z_i at 10 + 2(i-1) + {0, 1}.
StatusOr<ScenarioProgram> BuildBenchmarkProgram(const BenchmarkData& data, BenchmarkConstraint constraint,
                                                const RobustMethod& method);

}  // namespace drc::bench
