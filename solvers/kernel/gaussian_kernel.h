#pragma once

// The Gaussian kernel, its empirical MMD and the MMD-ball radii of the paper
// (section 2.1, Lemma 1 and eq. eps_verify). Samples are matrices with one
// sample per ROW (N x m). Error fields are JSON pointers relative to the root
// of an mmd/radius request ("/x", "/shift/train", ...); callers nesting the
// request elsewhere re-prefix them with Status::WithFieldPrefix.

#include <Eigen/Dense>
#include <optional>

#include "common/status.h"

namespace drc {

/// k(a, b) = exp(-||a - b||^2 / (2 bandwidth^2)) for two points of the same
/// length m; the bandwidth sigma is in the units of the points and must be
/// > 0 (not checked: this is the inner loop of every kernel computation).
double GaussianKernel(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double bandwidth);

/// The Gram matrix K(i, j) = k(a_i, b_j) between the rows of `a` (N x m) and
/// the rows of `b` (M x m): N x M. Squared distances are summed coordinate by
/// coordinate rather than via ||a||^2 + ||b||^2 - 2 a.b, which cancels
/// catastrophically for nearby points. Same preconditions as GaussianKernel.
Eigen::MatrixXd KernelMatrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double bandwidth);

/// The most samples MedianHeuristicBandwidth accepts: it stores all
/// N(N-1)/2 pair distances, 100 MB at this size.
inline constexpr int kMaxMedianHeuristicSamples = 5000;

/// The median heuristic bandwidth: the median of the N(N-1)/2 Euclidean
/// distances ||s_i - s_j||, i < j, between the rows of `samples` (N x m);
/// for an even count the mean of the two middle values. Uses O(N^2) memory.
/// Fails (invalid argument, EMPTY field, so the caller prefixes the path of
/// its samples) for fewer than 2 rows, no columns, non-finite entries, or a
/// median of 0 (more than half the pairs coincide: no usable length scale);
/// resource exhausted (empty field) above kMaxMedianHeuristicSamples rows.
StatusOr<double> MedianHeuristicBandwidth(const Eigen::MatrixXd& samples);

/// The unbiased estimate of MMD^2 between the distributions of the rows of
/// `x` (N x m) and `y` (M x m) under the Gaussian kernel of `bandwidth`.
/// N == M: exactly the paper's U-statistic
///   1/(N(N-1)) sum_{i != j} [k(x_i,x_j) + k(y_i,y_j) - k(x_i,y_j) - k(x_j,y_i)].
/// N != M: Gretton et al. (2012) eq. (3),
///   1/(N(N-1)) sum_{i!=j} k(x_i,x_j) + 1/(M(M-1)) sum_{i!=j} k(y_i,y_j)
///   - 2/(NM) sum_{i,j} k(x_i,y_j).
/// (The two differ at N == M only in whether the cross diagonal k(x_i,y_i) is
/// kept; the paper's form is the one it reports.) Can be negative. Fails at
/// "/x" or "/y" for fewer than 2 rows, no columns or non-finite entries, at
/// "/y" when the column counts differ, at "/bandwidth" unless it is finite
/// and > 0.
StatusOr<double> UnbiasedMmdSquared(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y,
                                    double bandwidth);

/// The MMD from an estimate of MMD^2: sqrt(max(0, mmd2)), because the
/// unbiased estimate dips below 0 when the distributions are close.
double MmdFromSquared(double mmd2);

/// Lemma 1 (Tolstikhin et al. 2017): with probability >= 1 - alpha the MMD
/// between the empirical distribution of `n` i.i.d. samples and the true one
/// is at most sqrt(C/n) + sqrt(2 C ln(1/alpha) / n), C = `kernel_bound` >=
/// sup k(x, x) (1 for the Gaussian kernel). Fails at "/n" for n < 1, at
/// "/alpha" unless 0 < alpha < 1, at "/kernel_bound" unless C is finite, > 0.
StatusOr<double> MmdBallRadius(int n, double alpha, double kernel_bound);

/// The MMD-ball radius under distribution shift (paper eq. eps_verify).
struct ShiftedRadius {
  double epsilon;        ///< concentration + shift_mmd: the radius to use.
  double concentration;  ///< MmdBallRadius(n, alpha, kernel_bound).
  double shift_mmd;      ///< MmdFromSquared(UnbiasedMmdSquared(train, test)).
  double bandwidth;      ///< The bandwidth the MMD was estimated with.
};

/// eps_verify = sqrt(C/n) + sqrt(2 C ln(1/alpha)/n) + MMD_hat(train, test):
/// the Lemma 1 ball around the training distribution grown by the estimated
/// distance to the shifted one (triangle inequality). `train` (N x m) and
/// `test` (M x m) are samples of the nominal and shifted distributions; the
/// bandwidth is `bandwidth` when given, else the median heuristic over
/// `train`. Fails at "/n", "/alpha", "/kernel_bound" as MmdBallRadius; at
/// "/shift/train" or "/shift/test" for bad samples (as UnbiasedMmdSquared,
/// and a failed median heuristic is reported at "/shift/train"); at
/// "/shift/bandwidth" for a given bandwidth that is not finite and > 0.
StatusOr<ShiftedRadius> ShiftedMmdRadius(int n, double alpha, double kernel_bound,
                                         const Eigen::MatrixXd& train, const Eigen::MatrixXd& test,
                                         std::optional<double> bandwidth);

}  // namespace drc
