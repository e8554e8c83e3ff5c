#include "solvers/kernel/bootstrap_radius.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "solvers/kernel/gaussian_kernel.h"

namespace drc {
namespace {

// Uniform index in [0, bound) without modulo bias: reject the lowest
// 2^64 mod bound raw values so the accepted range is a multiple of bound.
// The same draw as solvers/mpc/error_scenarios.cc (a layer above this one,
// hence the copy): std::uniform_int_distribution's output differs between
// standard libraries, and a seed must give the same radius everywhere.
std::uint64_t UniformIndex(std::mt19937_64& engine, std::uint64_t bound) {
  const std::uint64_t threshold = (std::uint64_t{0} - bound) % bound;
  for (;;) {
    const std::uint64_t raw = engine();
    if (raw >= threshold) return raw % bound;
  }
}

// k(x, x) = exp(-0 / (2 sigma^2)) is 0/0 when 2 sigma^2 underflows to 0, and
// an overflowing squared distance over an infinite 2 sigma^2 is inf/inf.
bool UsableBandwidth(double bandwidth) {
  const double twice_squared = 2.0 * bandwidth * bandwidth;
  return std::isfinite(bandwidth) && bandwidth > 0.0 && twice_squared > 0.0 && std::isfinite(twice_squared);
}

Status ValidateBootstrapSamples(const Eigen::MatrixXd& samples) {
  if (samples.rows() < 2 || samples.rows() > kMaxMedianHeuristicSamples) {
    return Status::Invalid("/samples", "need 2 to " + std::to_string(kMaxMedianHeuristicSamples) +
                                           " samples (rows), got " + std::to_string(samples.rows()));
  }
  if (samples.cols() < 1 || samples.cols() > kMaxBootstrapColumns) {
    return Status::Invalid("/samples", "samples need 1 to " + std::to_string(kMaxBootstrapColumns) +
                                           " coordinates (columns), got " + std::to_string(samples.cols()));
  }
  if (!samples.allFinite()) return Status::Invalid("/samples", "samples must be finite");
  return Status();
}

}  // namespace

StatusOr<BootstrapRadius> BootstrapMmdRadius(const Eigen::MatrixXd& samples, const BootstrapRadiusOptions& options) {
  DRC_RETURN_IF_ERROR(ValidateBootstrapSamples(samples));
  if (options.resamples < 1 || options.resamples > kMaxBootstrapResamples) {
    return Status::Invalid("/resamples", "resamples must be in [1, " + std::to_string(kMaxBootstrapResamples) +
                                             "], got " + std::to_string(options.resamples));
  }
  if (!(options.alpha > 0.0 && options.alpha < 1.0)) return Status::Invalid("/alpha", "alpha must be in (0, 1)");

  double bandwidth = 0.0;
  if (options.bandwidth.has_value()) {
    if (!UsableBandwidth(*options.bandwidth)) {
      return Status::Invalid("/bandwidth", "bandwidth must be finite and > 0 with 2 bandwidth^2 a finite nonzero double");
    }
    bandwidth = *options.bandwidth;
  } else {
    StatusOr<double> heuristic = MedianHeuristicBandwidth(samples);
    // The rows were checked above, so a failure here is about the data's
    // length scale; the row bound already kept it from resource exhaustion.
    if (!heuristic.ok()) return Status::Invalid("/samples", heuristic.status().message());
    if (!UsableBandwidth(*heuristic)) {
      return Status::Invalid("/samples", "the median pairwise distance is beyond the range of doubles; "
                                         "give the bandwidth explicitly");
    }
    bandwidth = *heuristic;
  }

  const Eigen::Index n = samples.rows();
  const Eigen::MatrixXd gram = KernelMatrix(samples, samples, bandwidth);
  const double n_squared = static_cast<double>(n) * static_cast<double>(n);

  // With c_i the number of times row i was drawn, the three sums of the
  // V-statistic are c'Kc, 1'K1 and 2 c'K1 (the cross term is c' times the
  // row sums), so N^2 MMD^2 = c'Kc - 2 c'K1 + 1'K1 = (c - 1)' K (c - 1).
  // That form is used: it is a sum of O(1/N)-sized terms instead of a
  // difference of three O(1) ones (no cancellation), it is >= 0 up to
  // rounding because K is positive semidefinite, and its product K (c - 1)
  // runs over K in memory order.
  std::mt19937_64 engine(options.seed);
  std::vector<int> counts(static_cast<size_t>(n));
  Eigen::VectorXd excess(n);
  Eigen::VectorXd product(n);
  std::vector<double> mmds(static_cast<size_t>(options.resamples));
  for (double& mmd : mmds) {
    std::fill(counts.begin(), counts.end(), 0);
    for (Eigen::Index a = 0; a < n; ++a) ++counts[UniformIndex(engine, static_cast<std::uint64_t>(n))];
    for (Eigen::Index i = 0; i < n; ++i) excess(i) = counts[static_cast<size_t>(i)] - 1.0;
    product.noalias() = gram * excess;
    mmd = MmdFromSquared(excess.dot(product) / n_squared);
  }

  // k = ceil((1 - alpha) B) = B - floor(alpha B) in exact arithmetic. In
  // doubles neither form is safe for a decimal alpha: (1 - 0.7) * 10 is
  // 3.0000000000000004 (ceil: 4, meant 3) and 0.29 * 100 is
  // 28.999999999999996 (floor: 28, meant 29). alpha B is off its exact value
  // by at most about 2 ulps (alpha's rounding and the product's), so a
  // product within 4 ulps of an integer is taken as that integer.
  const int count = options.resamples;
  const double scaled = options.alpha * count;
  const double nearest = std::nearbyint(scaled);
  const double below = std::abs(scaled - nearest) <= 4.0 * std::numeric_limits<double>::epsilon() * scaled
                           ? nearest
                           : std::floor(scaled);
  const int rank = std::clamp(count - static_cast<int>(below), 1, count);
  std::nth_element(mmds.begin(), mmds.begin() + (rank - 1), mmds.end());

  BootstrapRadius radius;
  radius.epsilon = mmds[static_cast<size_t>(rank - 1)];
  radius.bandwidth = bandwidth;
  radius.resamples = count;
  return radius;
}

}  // namespace drc
