#pragma once

#include <string>

#include <Eigen/Dense>

#include "common/status.h"

namespace drc {

/// Relative asymmetry |M - M'| / max|M| accepted as rounding.
inline constexpr double kSymmetryTolerance = 1e-9;

/// `value` with six significant digits, for error messages.
std::string FormatNumber(double value);

/// "rows x cols", for error messages.
std::string MatrixShape(const Eigen::MatrixXd& matrix);

/// Checks that `matrix` (called `name` in messages) is size x size, finite
/// and symmetric to kSymmetryTolerance; on success `eigenvalues` holds the
/// ascending eigenvalues of its symmetric part. Fails with kInvalidArgument
/// at `field`.
Status CheckSymmetricMatrix(const Eigen::MatrixXd& matrix, int size, const std::string& field, const char* name,
                            Eigen::VectorXd* eigenvalues);

}  // namespace drc
