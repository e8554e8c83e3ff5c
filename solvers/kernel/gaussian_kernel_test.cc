#include "solvers/kernel/gaussian_kernel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace drc {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Rows of independent normal samples with the given mean per coordinate.
Eigen::MatrixXd NormalSamples(int rows, int cols, double mean, uint64_t seed) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal(mean, 1.0);
  Eigen::MatrixXd samples(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) samples(i, j) = normal(engine);
  }
  return samples;
}

// The kernel written out from its definition, independent of the library's.
double DirectKernel(const Eigen::MatrixXd& a, int i, const Eigen::MatrixXd& b, int j,
                    double bandwidth) {
  double squared = 0.0;
  for (int k = 0; k < a.cols(); ++k) squared += std::pow(a(i, k) - b(j, k), 2);
  return std::exp(-squared / (2.0 * bandwidth * bandwidth));
}

// The paper's U-statistic as the literal double loop over i != j.
double DirectPaperMmdSquared(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, double bandwidth) {
  const int n = static_cast<int>(x.rows());
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      sum += DirectKernel(x, i, x, j, bandwidth) + DirectKernel(y, i, y, j, bandwidth) -
             DirectKernel(x, i, y, j, bandwidth) - DirectKernel(x, j, y, i, bandwidth);
    }
  }
  return sum / (n * (n - 1.0));
}

// Gretton et al. (2012) eq. (3) as literal loops.
double DirectGrettonMmdSquared(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y,
                               double bandwidth) {
  const int m = static_cast<int>(x.rows());
  const int n = static_cast<int>(y.rows());
  double within_x = 0.0, within_y = 0.0, cross = 0.0;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      if (i != j) within_x += DirectKernel(x, i, x, j, bandwidth);
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j) within_y += DirectKernel(y, i, y, j, bandwidth);
    }
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) cross += DirectKernel(x, i, y, j, bandwidth);
  }
  return within_x / (m * (m - 1.0)) + within_y / (n * (n - 1.0)) - 2.0 * cross / (m * n);
}

TEST(GaussianKernel, MatchesDefinition) {
  // ||(0,0) - (3,4)||^2 = 25, 2 sigma^2 = 50.
  EXPECT_NEAR(GaussianKernel(Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 4), 5.0), std::exp(-0.5),
              1e-15);
  EXPECT_EQ(GaussianKernel(Eigen::Vector2d(1, 2), Eigen::Vector2d(1, 2), 0.3), 1.0);
}

TEST(KernelMatrix, ShapeAndEntries) {
  const Eigen::MatrixXd a = NormalSamples(4, 3, 0.0, 7);
  const Eigen::MatrixXd b = NormalSamples(6, 3, 1.0, 8);
  const Eigen::MatrixXd gram = KernelMatrix(a, b, 0.8);
  ASSERT_EQ(gram.rows(), 4);
  ASSERT_EQ(gram.cols(), 6);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(gram(i, j), DirectKernel(a, i, b, j, 0.8), 1e-15);
  }
}

TEST(MedianHeuristic, HandExamples) {
  // Distances 1, 3, 7, 2, 6, 4 -> sorted 1 2 3 4 6 7 -> (3 + 4) / 2.
  Eigen::MatrixXd four(4, 1);
  four << 0, 1, 3, 7;
  ASSERT_TRUE(MedianHeuristicBandwidth(four).ok());
  EXPECT_DOUBLE_EQ(*MedianHeuristicBandwidth(four), 3.5);
  // Distances 1, 3, 2 -> median 2.
  Eigen::MatrixXd three(3, 1);
  three << 0, 1, 3;
  EXPECT_DOUBLE_EQ(*MedianHeuristicBandwidth(three), 2.0);
  // One pair in 2-D: the 3-4-5 triangle.
  Eigen::MatrixXd pair(2, 2);
  pair << 0, 0, 3, 4;
  EXPECT_DOUBLE_EQ(*MedianHeuristicBandwidth(pair), 5.0);
  // Three equal points and one apart: distances 0 0 0 1 1 1 -> 0.5.
  Eigen::MatrixXd mostly_equal(4, 1);
  mostly_equal << 2, 2, 2, 3;
  EXPECT_DOUBLE_EQ(*MedianHeuristicBandwidth(mostly_equal), 0.5);
}

TEST(MedianHeuristic, Errors) {
  EXPECT_EQ(MedianHeuristicBandwidth(Eigen::MatrixXd::Zero(1, 2)).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(MedianHeuristicBandwidth(Eigen::MatrixXd::Zero(3, 0)).status().code(),
            StatusCode::kInvalidArgument);
  Eigen::MatrixXd with_nan(2, 1);
  with_nan << 0, kNan;
  EXPECT_EQ(MedianHeuristicBandwidth(with_nan).status().code(), StatusCode::kInvalidArgument);
  // Distances: six 0 and four 1 -> median 0.
  Eigen::MatrixXd zero_median(5, 1);
  zero_median << 1, 1, 1, 1, 2;
  const auto zero = MedianHeuristicBandwidth(zero_median);
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(zero.status().field(), "");  // the caller prefixes its own path
  EXPECT_EQ(MedianHeuristicBandwidth(Eigen::MatrixXd::Zero(kMaxMedianHeuristicSamples + 1, 1))
                .status()
                .code(),
            StatusCode::kResourceExhausted);
}

TEST(UnbiasedMmdSquared, EqualSizesMatchPaperLoop) {
  const Eigen::MatrixXd x = NormalSamples(13, 2, 0.0, 1);
  const Eigen::MatrixXd y = NormalSamples(13, 2, 0.5, 2);
  for (double bandwidth : {0.3, 1.0, 4.0}) {
    const auto mmd2 = UnbiasedMmdSquared(x, y, bandwidth);
    ASSERT_TRUE(mmd2.ok());
    EXPECT_NEAR(*mmd2, DirectPaperMmdSquared(x, y, bandwidth), 1e-13);
  }
}

TEST(UnbiasedMmdSquared, UnequalSizesMatchGrettonLoop) {
  const Eigen::MatrixXd x = NormalSamples(9, 3, 0.0, 3);
  const Eigen::MatrixXd y = NormalSamples(15, 3, 0.2, 4);
  const auto mmd2 = UnbiasedMmdSquared(x, y, 1.3);
  ASSERT_TRUE(mmd2.ok());
  EXPECT_NEAR(*mmd2, DirectGrettonMmdSquared(x, y, 1.3), 1e-13);
  EXPECT_NEAR(*UnbiasedMmdSquared(y, x, 1.3), *mmd2, 1e-13);
}

TEST(UnbiasedMmdSquared, SameDistributionNearZeroShiftedPositive) {
  const Eigen::MatrixXd x = NormalSamples(300, 2, 0.0, 11);
  // The identical set: every bracket k(xi,xj)+k(xi,xj)-k(xi,xj)-k(xj,xi) is 0.
  EXPECT_NEAR(*UnbiasedMmdSquared(x, x, 1.0), 0.0, 1e-14);
  // An independent draw from the same distribution: the estimate's standard
  // deviation is O(1/N), about 0.003 here.
  const Eigen::MatrixXd same = NormalSamples(300, 2, 0.0, 12);
  EXPECT_LT(std::abs(*UnbiasedMmdSquared(x, same, 1.0)), 0.02);
  // Mean shifted by 2 per coordinate: for N(0,I) vs N(delta,I) in m = 2 and
  // sigma = 1, E k over a difference N(mu, 2I) is 3^(-m/2) exp(-|mu|^2/6), so
  // the population MMD^2 is 2/3 (1 - exp(-8/6)) = 0.491.
  const Eigen::MatrixXd shifted = NormalSamples(300, 2, 2.0, 13);
  const double shifted_mmd2 = *UnbiasedMmdSquared(x, shifted, 1.0);
  EXPECT_GT(shifted_mmd2, 0.4);
  EXPECT_LT(shifted_mmd2, 0.6);
}

TEST(UnbiasedMmdSquared, CanBeNegative) {
  // Same points, swapped order: 1/2 * 2 * (2 k(0,1) - 2) = 2 (e^-1/2 - 1).
  Eigen::MatrixXd x(2, 1), y(2, 1);
  x << 0, 1;
  y << 1, 0;
  EXPECT_NEAR(*UnbiasedMmdSquared(x, y, 1.0), 2.0 * (std::exp(-0.5) - 1.0), 1e-15);
}

TEST(UnbiasedMmdSquared, Errors) {
  const Eigen::MatrixXd good = NormalSamples(3, 2, 0.0, 5);
  auto field_of = [](const StatusOr<double>& result) {
    EXPECT_FALSE(result.ok());
    EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument);
    return result.status().field();
  };
  EXPECT_EQ(field_of(UnbiasedMmdSquared(good.topRows(1), good, 1.0)), "/x");
  EXPECT_EQ(field_of(UnbiasedMmdSquared(good, good.topRows(1), 1.0)), "/y");
  EXPECT_EQ(field_of(UnbiasedMmdSquared(Eigen::MatrixXd(3, 0), good, 1.0)), "/x");
  EXPECT_EQ(field_of(UnbiasedMmdSquared(good, good.leftCols(1), 1.0)), "/y");
  Eigen::MatrixXd with_nan = good;
  with_nan(1, 1) = kNan;
  EXPECT_EQ(field_of(UnbiasedMmdSquared(with_nan, good, 1.0)), "/x");
  EXPECT_EQ(field_of(UnbiasedMmdSquared(good, with_nan, 1.0)), "/y");
  for (double bad : {0.0, -1.0, kNan, kInfinity}) {
    EXPECT_EQ(field_of(UnbiasedMmdSquared(good, good, bad)), "/bandwidth");
  }
}

TEST(MmdFromSquared, ClampsNegative) {
  EXPECT_EQ(MmdFromSquared(-0.1), 0.0);
  EXPECT_EQ(MmdFromSquared(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MmdFromSquared(4.0), 2.0);
}

TEST(MmdBallRadius, HandValueAtThirtyFour) {
  // sqrt(1/34)          = 0.171498585142509
  // ln(1/0.05) = ln 20  = 2.995732273553991
  // 2 * 2.99573227 / 34 = 0.176219545503176, sqrt = 0.419785118248820
  // sum                 = 0.591283703391329
  const auto radius = MmdBallRadius(34, 0.05, 1.0);
  ASSERT_TRUE(radius.ok());
  EXPECT_NEAR(*radius, 0.591283703391329, 1e-12);
  // Both terms scale with sqrt(C).
  EXPECT_NEAR(*MmdBallRadius(34, 0.05, 4.0), 2.0 * 0.591283703391329, 1e-12);
}

TEST(MmdBallRadius, FiniteAtTheEndsOfTheDoubleRange) {
  // The smallest positive double: ln(4.94e-324) = -744.4400719213812
  // (1/alpha is inf, so log(1/alpha) would be too); n = 1, K = 1 gives
  // 1 + sqrt(2 * 744.4400719213812) = 39.58600969059592.
  const auto tiny_alpha = MmdBallRadius(1, std::numeric_limits<double>::denorm_min(), 1.0);
  ASSERT_TRUE(tiny_alpha.ok());
  EXPECT_NEAR(*tiny_alpha, 39.58600969059592, 1e-9);
  // K = DBL_MAX: 2 K log 20 overflows, sqrt(K) (1 + sqrt(2 ln 20)) =
  // 1.340780792994260e154 * 3.4477468 = 4.62267272968367e154 does not.
  const auto huge_bound = MmdBallRadius(1, 0.05, std::numeric_limits<double>::max());
  ASSERT_TRUE(huge_bound.ok());
  EXPECT_NEAR(*huge_bound / 4.62267272968367e154, 1.0, 1e-12);
}

TEST(MmdBallRadius, Errors) {
  auto field_of = [](const StatusOr<double>& result) {
    EXPECT_FALSE(result.ok());
    return result.status().field();
  };
  EXPECT_EQ(field_of(MmdBallRadius(0, 0.05, 1.0)), "/n");
  EXPECT_EQ(field_of(MmdBallRadius(-3, 0.05, 1.0)), "/n");
  for (double bad : {0.0, 1.0, -0.5, 1.5, kNan}) {
    EXPECT_EQ(field_of(MmdBallRadius(10, bad, 1.0)), "/alpha");
  }
  for (double bad : {0.0, -1.0, kNan, kInfinity}) {
    EXPECT_EQ(field_of(MmdBallRadius(10, 0.05, bad)), "/kernel_bound");
  }
}

TEST(ShiftedMmdRadius, AddsShiftMmdToConcentration) {
  const Eigen::MatrixXd train = NormalSamples(40, 2, 0.0, 21);
  const Eigen::MatrixXd test = NormalSamples(30, 2, 1.0, 22);
  const auto given = ShiftedMmdRadius(40, 0.05, 1.0, train, test, 0.7);
  ASSERT_TRUE(given.ok());
  const double expected_shift = std::sqrt(DirectGrettonMmdSquared(train, test, 0.7));
  EXPECT_NEAR(given->shift_mmd, expected_shift, 1e-12);
  EXPECT_NEAR(given->concentration, std::sqrt(1.0 / 40) + std::sqrt(2.0 * std::log(20.0) / 40),
              1e-14);
  EXPECT_DOUBLE_EQ(given->epsilon, given->concentration + given->shift_mmd);
  EXPECT_EQ(given->bandwidth, 0.7);

  const auto heuristic = ShiftedMmdRadius(40, 0.05, 1.0, train, test, std::nullopt);
  ASSERT_TRUE(heuristic.ok());
  EXPECT_EQ(heuristic->bandwidth, *MedianHeuristicBandwidth(train));
  EXPECT_NEAR(heuristic->shift_mmd,
              std::sqrt(DirectGrettonMmdSquared(train, test, heuristic->bandwidth)), 1e-12);
}

TEST(ShiftedMmdRadius, NegativeEstimateAddsNothing) {
  Eigen::MatrixXd x(2, 1), y(2, 1);
  x << 0, 1;
  y << 1, 0;
  const auto radius = ShiftedMmdRadius(10, 0.1, 1.0, x, y, 1.0);
  ASSERT_TRUE(radius.ok());
  EXPECT_EQ(radius->shift_mmd, 0.0);
  EXPECT_EQ(radius->epsilon, radius->concentration);
}

TEST(ShiftedMmdRadius, Errors) {
  const Eigen::MatrixXd good = NormalSamples(4, 2, 0.0, 31);
  auto field_of = [](const StatusOr<ShiftedRadius>& result) {
    EXPECT_FALSE(result.ok());
    return result.status().field();
  };
  EXPECT_EQ(field_of(ShiftedMmdRadius(0, 0.05, 1.0, good, good, 1.0)), "/n");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 1.0, 1.0, good, good, 1.0)), "/alpha");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 0.0, good, good, 1.0)), "/kernel_bound");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 1.0, good, good, 0.0)), "/shift/bandwidth");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 1.0, good, good, kNan)), "/shift/bandwidth");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 1.0, good.topRows(1), good, 1.0)), "/shift/train");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 1.0, good.topRows(1), good, std::nullopt)),
            "/shift/train");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 1.0, good, good.topRows(1), 1.0)), "/shift/test");
  EXPECT_EQ(field_of(ShiftedMmdRadius(4, 0.05, 1.0, good, good.leftCols(1), std::nullopt)),
            "/shift/test");
  EXPECT_EQ(
      field_of(ShiftedMmdRadius(4, 0.05, 1.0, Eigen::MatrixXd::Ones(4, 2), good, std::nullopt)),
      "/shift/train");  // all train samples equal: median heuristic is 0
}

}  // namespace
}  // namespace drc
