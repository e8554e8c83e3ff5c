#include "solvers/common/matrix_checks.h"

#include <cstdio>

namespace drc {

std::string FormatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

std::string MatrixShape(const Eigen::MatrixXd& matrix) {
  return std::to_string(matrix.rows()) + " x " + std::to_string(matrix.cols());
}

Status CheckSymmetricMatrix(const Eigen::MatrixXd& matrix, int size, const std::string& field, const char* name,
                            Eigen::VectorXd* eigenvalues) {
  if (size < 1) return Status::Invalid(field, std::string(name) + " needs a system dimension >= 1");
  if (matrix.rows() != size || matrix.cols() != size) {
    return Status::Invalid(field, std::string(name) + " must be " + std::to_string(size) + " x " +
                                      std::to_string(size) + ", got " + MatrixShape(matrix));
  }
  if (!matrix.allFinite()) return Status::Invalid(field, std::string(name) + " must be finite");
  const double scale = matrix.cwiseAbs().maxCoeff();
  const double asymmetry = (matrix - matrix.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > kSymmetryTolerance * scale) {
    return Status::Invalid(field, std::string(name) + " must be symmetric; |M - M'| reaches " +
                                      FormatNumber(asymmetry));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(0.5 * (matrix + matrix.transpose()),
                                                              Eigen::EigenvaluesOnly);
  if (solver.info() != Eigen::Success) {
    return Status::Invalid(field, std::string("the eigenvalues of ") + name + " did not converge");
  }
  *eigenvalues = solver.eigenvalues();
  return Status();
}

}  // namespace drc
