#include "solvers/mpc/lti_system.h"

#include <Eigen/Eigenvalues>

#include <cstdio>
#include <string>

namespace drc {
namespace {

constexpr double kSymmetryTolerance = 1e-9;
constexpr double kDefinitenessTolerance = 1e-12;

std::string FormatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

std::string Shape(const Eigen::MatrixXd& matrix) {
  return std::to_string(matrix.rows()) + " x " + std::to_string(matrix.cols());
}

// Shared by Q and R: both must be square of `size`, finite and symmetric
// before their eigenvalues mean anything. On success `eigenvalues` holds the
// ascending eigenvalues of the symmetrized matrix.
Status CheckSymmetric(const Eigen::MatrixXd& matrix, int size, const std::string& field,
                      const char* name, Eigen::VectorXd* eigenvalues) {
  if (size < 1) return Status::Invalid(field, std::string(name) + " needs a system dimension >= 1");
  if (matrix.rows() != size || matrix.cols() != size) {
    return Status::Invalid(field, std::string(name) + " must be " + std::to_string(size) + " x " +
                                      std::to_string(size) + ", got " + Shape(matrix));
  }
  if (!matrix.allFinite()) return Status::Invalid(field, std::string(name) + " must be finite");
  const double scale = matrix.cwiseAbs().maxCoeff();
  const double asymmetry = (matrix - matrix.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > kSymmetryTolerance * scale) {
    return Status::Invalid(field, std::string(name) + " must be symmetric; |M - M'| reaches " +
                                      FormatNumber(asymmetry));
  }
  const Eigen::MatrixXd symmetric = 0.5 * (matrix + matrix.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(symmetric, Eigen::EigenvaluesOnly);
  if (solver.info() != Eigen::Success) {
    return Status::Invalid(field, std::string("the eigenvalues of ") + name + " did not converge");
  }
  *eigenvalues = solver.eigenvalues();
  return Status();
}

}  // namespace

Status ValidateLtiSystem(const LtiSystem& system) {
  const Eigen::Index n = system.A.rows();
  if (n < 1 || system.A.cols() != n) {
    return Status::Invalid("/system/A", "A must be square with at least one state, got " + Shape(system.A));
  }
  if (n > kMaxLtiDimension) {
    return Status::Invalid("/system/A", "at most " + std::to_string(kMaxLtiDimension) +
                                            " states are supported, got " + std::to_string(n));
  }
  if (!system.A.allFinite()) return Status::Invalid("/system/A", "A must be finite");
  if (system.B.rows() != n || system.B.cols() < 1) {
    return Status::Invalid("/system/B", "B must be " + std::to_string(n) +
                                            " x m with at least one input, got " + Shape(system.B));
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
  DRC_RETURN_IF_ERROR(CheckSymmetric(cost.Q, n, "/cost/Q", "Q", &eigenvalues));
  if (eigenvalues(0) < -kDefinitenessTolerance * eigenvalues.cwiseAbs().maxCoeff()) {
    return Status::Invalid("/cost/Q", "Q must be positive semidefinite; its smallest eigenvalue is " +
                                          FormatNumber(eigenvalues(0)));
  }
  DRC_RETURN_IF_ERROR(CheckSymmetric(cost.R, m, "/cost/R", "R", &eigenvalues));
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
