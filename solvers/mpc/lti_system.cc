#include "solvers/mpc/lti_system.h"

#include "solvers/common/matrix_checks.h"

#include <Eigen/Eigenvalues>

#include <cstdio>
#include <string>

namespace drc {
namespace {

constexpr double kDefinitenessTolerance = 1e-12;

}  // namespace

Status ValidateLtiSystem(const LtiSystem& system) {
  const Eigen::Index n = system.A.rows();
  if (n < 1 || system.A.cols() != n) {
    return Status::Invalid("/system/A", "A must be square with at least one state, got " + MatrixShape(system.A));
  }
  if (n > kMaxLtiDimension) {
    return Status::Invalid("/system/A", "at most " + std::to_string(kMaxLtiDimension) +
                                            " states are supported, got " + std::to_string(n));
  }
  if (!system.A.allFinite()) return Status::Invalid("/system/A", "A must be finite");
  if (system.B.rows() != n || system.B.cols() < 1) {
    return Status::Invalid("/system/B", "B must be " + std::to_string(n) +
                                            " x m with at least one input, got " + MatrixShape(system.B));
  }
  if (system.B.cols() > kMaxLtiDimension) {
    return Status::Invalid("/system/B", "at most " + std::to_string(kMaxLtiDimension) +
                                            " inputs are supported, got " + std::to_string(system.B.cols()));
  }
  if (!system.B.allFinite()) return Status::Invalid("/system/B", "B must be finite");
  return Status();
}

Status ValidateCost(const QuadraticCost& cost, int n, int m) {
  Eigen::VectorXd eigenvalues;
  DRC_RETURN_IF_ERROR(CheckSymmetricMatrix(cost.Q, n, "/cost/Q", "Q", &eigenvalues));
  if (eigenvalues(0) < -kDefinitenessTolerance * eigenvalues.cwiseAbs().maxCoeff()) {
    return Status::Invalid("/cost/Q", "Q must be positive semidefinite; its smallest eigenvalue is " +
                                          FormatNumber(eigenvalues(0)));
  }
  DRC_RETURN_IF_ERROR(CheckSymmetricMatrix(cost.R, m, "/cost/R", "R", &eigenvalues));
  const double largest = eigenvalues(m - 1);
  // A relative floor rather than > 0: an R that is positive definite only
  // by rounding makes (R + B'PB)^-1 meaningless.
  if (!(largest > 0) || eigenvalues(0) <= kDefinitenessTolerance * largest) {
    return Status::Invalid("/cost/R", "R must be positive definite; its smallest eigenvalue is " +
                                          FormatNumber(eigenvalues(0)));
  }
  return Status();
}

}  // namespace drc
