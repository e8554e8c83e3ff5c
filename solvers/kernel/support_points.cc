#include "solvers/kernel/support_points.h"

#include <climits>
#include <cmath>
#include <random>

namespace drc {
namespace {

constexpr int kMinPointsPerDim = 2;
constexpr int kMaxPointsPerDim = 64;
// Beyond three coordinates the tensor grid is replaced by random points.
constexpr int kMaxGridDimension = 3;

}  // namespace

int SupportGridPointCount(const SupportGridOptions& options, int dimension) {
  if (dimension < 1 || options.points_per_dim < 1) return 0;
  const int exponent = dimension < kMaxGridDimension ? dimension : kMaxGridDimension;
  long long count = 1;
  for (int k = 0; k < exponent; ++k) {
    count *= options.points_per_dim;
    if (count > INT_MAX) return INT_MAX;
  }
  return static_cast<int>(count);
}

Status SupportGridOptions::Validate(int dimension) const {
  const auto fail = [](const std::string& reason) { return Status::Invalid("", reason); };
  if (points_per_dim < kMinPointsPerDim || points_per_dim > kMaxPointsPerDim) {
    return fail("points_per_dim must be in [" + std::to_string(kMinPointsPerDim) + ", " +
                std::to_string(kMaxPointsPerDim) + "], got " + std::to_string(points_per_dim));
  }
  if (!std::isfinite(margin) || margin < 0.0) return fail("margin must be finite and >= 0");
  if (dimension < 1) return fail("dimension must be >= 1");
  const int count = SupportGridPointCount(*this, dimension);
  if (count > kMaxSupportGridPoints) {
    return fail("grid of " + std::to_string(count) + " points exceeds the limit of " +
                std::to_string(kMaxSupportGridPoints) + "; lower points_per_dim");
  }
  return Status();
}

Eigen::MatrixXd SupportPoints(const Eigen::MatrixXd& scenarios, const SupportGridOptions& options) {
  const Eigen::Index dimension = scenarios.cols();
  if (scenarios.rows() == 0 || !scenarios.allFinite() ||
      !options.Validate(static_cast<int>(dimension)).ok()) {
    return scenarios;
  }
  const Eigen::RowVectorXd low = scenarios.colwise().minCoeff().array() - options.margin;
  const Eigen::RowVectorXd high = scenarios.colwise().maxCoeff().array() + options.margin;
  const int grid_count = SupportGridPointCount(options, static_cast<int>(dimension));

  Eigen::MatrixXd points(scenarios.rows() + grid_count, dimension);
  points.topRows(scenarios.rows()) = scenarios;
  const Eigen::Index first = scenarios.rows();

  if (dimension <= kMaxGridDimension) {
    const int per_dim = options.points_per_dim;
    for (int index = 0; index < grid_count; ++index) {
      // Mixed-radix digits of `index`, least significant in the last
      // coordinate, give row-major order.
      int rest = index;
      for (Eigen::Index j = dimension - 1; j >= 0; --j) {
        const int digit = rest % per_dim;
        rest /= per_dim;
        // The end points are set exactly, not reached by accumulation, so
        // the box edges are the scenario range +- margin to the last bit.
        const double fraction = static_cast<double>(digit) / (per_dim - 1);
        points(first + index, j) =
            digit == per_dim - 1 ? high[j] : low[j] + fraction * (high[j] - low[j]);
      }
    }
    return points;
  }

  std::mt19937_64 engine(options.seed);
  constexpr double kTwoToMinus53 = 1.0 / 9007199254740992.0;
  for (int index = 0; index < grid_count; ++index) {
    for (Eigen::Index j = 0; j < dimension; ++j) {
      const double unit = static_cast<double>(engine() >> 11) * kTwoToMinus53;
      points(first + index, j) = low[j] + unit * (high[j] - low[j]);
    }
  }
  return points;
}

}  // namespace drc
