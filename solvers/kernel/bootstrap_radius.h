#pragma once

// The bootstrap MMD-ball radius: the practical counterpart of Lemma 1's
// worst-case bound (solvers/kernel/gaussian_kernel.h, MmdBallRadius). Lemma 1
// holds for every distribution and is therefore far larger than the MMD
// between P_N and the distribution that actually generated the samples; the
// bootstrap estimates that MMD's (1 - alpha) quantile from the samples
// themselves. Samples are matrices with one sample per ROW (N x m). As in
// gaussian_kernel.h, error fields are JSON pointers relative to the root of a
// radius request ("/samples", "/resamples", "/alpha", "/bandwidth").

#include <Eigen/Dense>
#include <cstdint>
#include <optional>

#include "common/status.h"

namespace drc {

/// The most resamples BootstrapMmdRadius accepts (B).
inline constexpr int kMaxBootstrapResamples = 100000;
/// The most coordinates (columns) of a bootstrap sample, as for every
/// scenario set of the service.
inline constexpr int kMaxBootstrapColumns = 64;

/// Settings of BootstrapMmdRadius.
struct BootstrapRadiusOptions {
  int resamples = 200;            ///< B, in [1, 100000]
  double alpha = 0.15;            ///< the radius is the (1 - alpha) quantile; in (0, 1)
  std::uint64_t seed = 1;         ///< std::mt19937_64 seed of the resampling
  std::optional<double> bandwidth;  ///< Gaussian bandwidth; absent: median heuristic over `samples`
};

/// What BootstrapMmdRadius found.
struct BootstrapRadius {
  double epsilon = 0;    ///< the (1 - alpha) quantile of the B bootstrap MMDs
  double bandwidth = 0;  ///< the bandwidth used
  int resamples = 0;     ///< B
};

/// The bootstrap estimate of the radius of the MMD ball around the empirical
/// distribution P_N of the rows of `samples` (N x m) that holds the true
/// distribution with probability about 1 - alpha: the (1 - alpha) quantile of
/// MMD(P*_b, P_N) over B resamples P*_b (N rows drawn with replacement), the
/// MMD being the biased (V-statistic) one, sqrt of
///   1/N^2 sum_ab k(s*_a, s*_b) + 1/N^2 sum_ij k(s_i, s_j) - 2/N^2 sum_a,j k(s*_a, s_j).
/// The quantile is the k-th smallest of the B values (1-based), k =
/// max(1, ceil((1 - alpha) B)) = max(1, B - floor(alpha B)), with an alpha B
/// within 4 ulps of an integer taken as that integer, so that a decimal
/// alpha lands on the order statistic it means (alpha = 0.15, B = 200: the
/// 170th; alpha = 0.29, B = 100: the 71st, although 0.29 * 100 is
/// 28.999999999999996 in doubles). The bandwidth is options.bandwidth, else the median
/// heuristic over `samples` (MedianHeuristicBandwidth). The N x N Gram matrix
/// is computed once (8 N^2 bytes, 200 MB at N = 5000); each resample costs
/// N^2 multiply-adds on it and no kernel evaluation, so the call costs about
/// B N^2 of them. The draws are fixed by options.seed alone (not by the
/// standard library): equal inputs give bit-identical answers.
/// Fails with kInvalidArgument at
/// - "/samples" for fewer than 2 or more than kMaxMedianHeuristicSamples
///   (5000) rows, no or more than kMaxBootstrapColumns (64) columns,
///   non-finite entries, or (no bandwidth given) a median heuristic that
///   finds no usable length scale (a median pairwise distance of 0 or beyond
///   the range of doubles);
/// - "/resamples" unless 1 <= resamples <= kMaxBootstrapResamples;
/// - "/alpha" unless 0 < alpha < 1;
/// - "/bandwidth" unless the given bandwidth is finite and > 0 with
///   2 bandwidth^2 a finite nonzero double (so no kernel value is 0/0).
StatusOr<BootstrapRadius> BootstrapMmdRadius(const Eigen::MatrixXd& samples, const BootstrapRadiusOptions& options);

}  // namespace drc
