#include "solvers/kernel/gaussian_kernel.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace drc {
namespace {

double SquaredDistance(const Eigen::MatrixXd& a, Eigen::Index row_a, const Eigen::MatrixXd& b,
                       Eigen::Index row_b) {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < a.cols(); ++k) {
    const double difference = a(row_a, k) - b(row_b, k);
    sum += difference * difference;
  }
  return sum;
}

double KernelOfSquaredDistance(double squared_distance, double bandwidth) {
  return std::exp(-squared_distance / (2.0 * bandwidth * bandwidth));
}

// A U-statistic needs two distinct samples, and a zero-column matrix would
// make every kernel value 1 and the MMD silently 0.
Status ValidateSamples(const Eigen::MatrixXd& samples, const std::string& field) {
  if (samples.rows() < 2) {
    return Status::Invalid(field,
                           "need at least 2 samples (rows), got " + std::to_string(samples.rows()));
  }
  if (samples.cols() < 1) return Status::Invalid(field, "samples have no coordinates (columns)");
  if (!samples.allFinite()) return Status::Invalid(field, "samples must be finite");
  return Status();
}

Status ValidateBandwidth(double bandwidth, const std::string& field) {
  if (!std::isfinite(bandwidth) || bandwidth <= 0.0) {
    return Status::Invalid(field, "bandwidth must be finite and > 0");
  }
  return Status();
}

// Sum over i != j of k(a_i, a_j): the diagonal is skipped rather than
// subtracted afterwards so the result carries no cancellation error.
double OffDiagonalKernelSum(const Eigen::MatrixXd& a, double bandwidth) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < a.rows(); ++j) {
      sum += KernelOfSquaredDistance(SquaredDistance(a, i, a, j), bandwidth);
    }
  }
  return 2.0 * sum;  // k is symmetric
}

StatusOr<double> MmdSquaredWithFields(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y,
                                      double bandwidth, const std::string& x_field,
                                      const std::string& y_field,
                                      const std::string& bandwidth_field) {
  DRC_RETURN_IF_ERROR(ValidateSamples(x, x_field));
  DRC_RETURN_IF_ERROR(ValidateSamples(y, y_field));
  if (x.cols() != y.cols()) {
    return Status::Invalid(y_field, "samples have " + std::to_string(y.cols()) +
                                        " columns, expected " + std::to_string(x.cols()));
  }
  DRC_RETURN_IF_ERROR(ValidateBandwidth(bandwidth, bandwidth_field));

  const double n_x = static_cast<double>(x.rows());
  const double n_y = static_cast<double>(y.rows());
  const double within_x = OffDiagonalKernelSum(x, bandwidth);
  const double within_y = OffDiagonalKernelSum(y, bandwidth);
  double cross_all = 0.0;
  double cross_diagonal = 0.0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index j = 0; j < y.rows(); ++j) {
      const double value = KernelOfSquaredDistance(SquaredDistance(x, i, y, j), bandwidth);
      cross_all += value;
      if (i == j) cross_diagonal += value;
    }
  }
  if (x.rows() == y.rows()) {
    // sum_{i != j} [k(x_i,y_j) + k(x_j,y_i)] = 2 * (all cross pairs - diagonal).
    return (within_x + within_y - 2.0 * (cross_all - cross_diagonal)) / (n_x * (n_x - 1.0));
  }
  return within_x / (n_x * (n_x - 1.0)) + within_y / (n_y * (n_y - 1.0)) -
         2.0 * cross_all / (n_x * n_y);
}

}  // namespace

double GaussianKernel(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double bandwidth) {
  return KernelOfSquaredDistance((a - b).squaredNorm(), bandwidth);
}

Eigen::MatrixXd KernelMatrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double bandwidth) {
  Eigen::MatrixXd gram(a.rows(), b.rows());
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < b.rows(); ++j) {
      gram(i, j) = KernelOfSquaredDistance(SquaredDistance(a, i, b, j), bandwidth);
    }
  }
  return gram;
}

StatusOr<double> MedianHeuristicBandwidth(const Eigen::MatrixXd& samples) {
  DRC_RETURN_IF_ERROR(ValidateSamples(samples, ""));
  const Eigen::Index n = samples.rows();
  if (n > kMaxMedianHeuristicSamples) {
    return Status(StatusCode::kResourceExhausted,
                  "median heuristic accepts at most " + std::to_string(kMaxMedianHeuristicSamples) +
                      " samples, got " + std::to_string(n) + "; give the bandwidth explicitly");
  }
  std::vector<double> distances;
  distances.reserve(static_cast<size_t>(n) * static_cast<size_t>(n - 1) / 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      distances.push_back(std::sqrt(SquaredDistance(samples, i, samples, j)));
    }
  }
  // nth_element instead of a full sort: the pair count grows as N^2.
  const size_t middle = distances.size() / 2;
  std::nth_element(distances.begin(), distances.begin() + static_cast<std::ptrdiff_t>(middle),
                   distances.end());
  double median = distances[middle];
  if (distances.size() % 2 == 0) {
    // After nth_element everything before `middle` is <= it, so the lower
    // middle value is the largest of that prefix.
    const double lower = *std::max_element(distances.begin(),
                                           distances.begin() + static_cast<std::ptrdiff_t>(middle));
    median = 0.5 * (lower + median);
  }
  if (!(median > 0.0)) {
    return Status::Invalid("",
                           "median pairwise distance is 0 (too many identical samples); "
                           "give the bandwidth explicitly");
  }
  return median;
}

StatusOr<double> UnbiasedMmdSquared(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y,
                                    double bandwidth) {
  return MmdSquaredWithFields(x, y, bandwidth, "/x", "/y", "/bandwidth");
}

double MmdFromSquared(double mmd2) { return std::sqrt(std::max(0.0, mmd2)); }

StatusOr<double> MmdBallRadius(int n, double alpha, double kernel_bound) {
  if (n < 1) return Status::Invalid("/n", "sample count must be >= 1");
  if (!(alpha > 0.0 && alpha < 1.0)) return Status::Invalid("/alpha", "alpha must be in (0, 1)");
  if (!std::isfinite(kernel_bound) || kernel_bound <= 0.0) {
    return Status::Invalid("/kernel_bound", "kernel bound must be finite and > 0");
  }
  // sqrt(K/n) + sqrt(2 K log(1/alpha) / n), factored as sqrt(K/n) (1 +
  // sqrt(2 log(1/alpha))) with -log(alpha): 1/alpha overflows for alpha
  // below 1/DBL_MAX (5e-324 gives log(inf)), and 2 K log(..) for K near
  // DBL_MAX. -log(alpha) <= 745 for every positive double, so the product
  // is at most 40 sqrt(DBL_MAX): always finite.
  const double count = static_cast<double>(n);
  return std::sqrt(kernel_bound / count) * (1.0 + std::sqrt(-2.0 * std::log(alpha)));
}

StatusOr<ShiftedRadius> ShiftedMmdRadius(int n, double alpha, double kernel_bound,
                                         const Eigen::MatrixXd& train, const Eigen::MatrixXd& test,
                                         std::optional<double> bandwidth) {
  StatusOr<double> concentration = MmdBallRadius(n, alpha, kernel_bound);
  if (!concentration.ok()) return concentration.status();

  double used_bandwidth = 0.0;
  if (bandwidth.has_value()) {
    DRC_RETURN_IF_ERROR(ValidateBandwidth(*bandwidth, "/shift/bandwidth"));
    used_bandwidth = *bandwidth;
  } else {
    StatusOr<double> heuristic = MedianHeuristicBandwidth(train);
    if (!heuristic.ok()) return heuristic.status().WithFieldPrefix("/shift/train");
    used_bandwidth = *heuristic;
  }

  StatusOr<double> mmd2 = MmdSquaredWithFields(train, test, used_bandwidth, "/shift/train",
                                               "/shift/test", "/shift/bandwidth");
  if (!mmd2.ok()) return mmd2.status();

  ShiftedRadius radius;
  radius.concentration = *concentration;
  radius.shift_mmd = MmdFromSquared(*mmd2);
  radius.epsilon = radius.concentration + radius.shift_mmd;
  radius.bandwidth = used_bandwidth;
  return radius;
}

}  // namespace drc
