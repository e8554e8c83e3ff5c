#include "solvers/kernel/bootstrap_radius.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "solvers/kernel/gaussian_kernel.h"

namespace drc {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Rows of independent standard normal samples.
Eigen::MatrixXd NormalSamples(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd samples(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) samples(i, j) = normal(engine);
  }
  return samples;
}

// One-dimensional points as an N x 1 sample matrix.
Eigen::MatrixXd Points(const std::vector<double>& values) {
  Eigen::MatrixXd samples(static_cast<Eigen::Index>(values.size()), 1);
  for (size_t i = 0; i < values.size(); ++i) samples(static_cast<Eigen::Index>(i), 0) = values[i];
  return samples;
}

double Kernel1d(double a, double b, double bandwidth) {
  return std::exp(-(a - b) * (a - b) / (2 * bandwidth * bandwidth));
}

// The biased MMD^2 between the resample `drawn` and the points, as the
// three literal sums of the V-statistic.
double VStatisticMmd2(const std::vector<double>& drawn, const std::vector<double>& points, double bandwidth) {
  const double n = static_cast<double>(points.size());
  double within_drawn = 0, within_points = 0, cross = 0;
  for (double a : drawn) {
    for (double b : drawn) within_drawn += Kernel1d(a, b, bandwidth);
  }
  for (double a : points) {
    for (double b : points) within_points += Kernel1d(a, b, bandwidth);
  }
  for (double a : drawn) {
    for (double b : points) cross += Kernel1d(a, b, bandwidth);
  }
  return (within_drawn + within_points - 2 * cross) / (n * n);
}

double Epsilon(const Eigen::MatrixXd& samples, BootstrapRadiusOptions options) {
  StatusOr<BootstrapRadius> radius = BootstrapMmdRadius(samples, options);
  EXPECT_TRUE(radius.ok()) << radius.status().ToString();
  return radius.ok() ? radius->epsilon : kNan;
}

// The i-th smallest (1-based) of the B bootstrap MMDs: alpha = (B - i + 1/2)/B
// has floor(alpha B) = B - i, so the quantile is that order statistic. The
// draws depend on the seed, N and B only, so every alpha sees the same B values.
double OrderStatistic(const Eigen::MatrixXd& samples, BootstrapRadiusOptions options, int i) {
  options.alpha = (options.resamples - i + 0.5) / options.resamples;
  return Epsilon(samples, options);
}

// How many of the B bootstrap MMDs are <= `threshold` (binary search over
// the order statistics, which are sorted).
int CountAtMost(const Eigen::MatrixXd& samples, const BootstrapRadiusOptions& options, double threshold) {
  int low = 0, high = options.resamples;  // v_(low) <= threshold < v_(high + 1)
  while (low < high) {
    const int middle = (low + high + 1) / 2;
    if (OrderStatistic(samples, options, middle) <= threshold) {
      low = middle;
    } else {
      high = middle - 1;
    }
  }
  return low;
}

// ---- two points: the resamples {a,a}, {b,b}, {a,b} ------------------------------

// N = 2, a = 0, b = 1, bandwidth 1, k = k(a, b) = exp(-1/2). For {a,a}:
// 1/4 [4 k(a,a)] + 1/4 [2 + 2k] - 2/4 [2 + 2k] = (1 - k)/2, the same for
// {b,b} by symmetry; {a,b} is P_N itself: 0. So the MMD is 0 with
// probability 1/2 and sqrt((1 - k)/2) with probability 1/4 + 1/4.
TEST(BootstrapMmdRadius, TwoPointsQuantileIsOneOfTheClosedFormValues) {
  const Eigen::MatrixXd samples = Points({0.0, 1.0});
  const double k = std::exp(-0.5);
  const double apart = std::sqrt((1 - k) / 2);
  EXPECT_NEAR(VStatisticMmd2({0.0, 0.0}, {0.0, 1.0}, 1.0), (1 - k) / 2, 1e-15);
  EXPECT_NEAR(VStatisticMmd2({1.0, 1.0}, {0.0, 1.0}, 1.0), (1 - k) / 2, 1e-15);
  EXPECT_NEAR(VStatisticMmd2({0.0, 1.0}, {0.0, 1.0}, 1.0), 0.0, 1e-15);

  BootstrapRadiusOptions options;
  options.bandwidth = 1.0;
  options.resamples = 200;
  // alpha = 0.15: the 170th smallest of 200; it is 0 only if 170 or more of
  // the 200 resamples are {a,b} (P(Binomial(200, 1/2) >= 170) < 1e-20).
  options.alpha = 0.15;
  StatusOr<BootstrapRadius> radius = BootstrapMmdRadius(samples, options);
  ASSERT_TRUE(radius.ok()) << radius.status().ToString();
  EXPECT_NEAR(radius->epsilon, apart, 1e-15);
  EXPECT_EQ(radius->bandwidth, 1.0);
  EXPECT_EQ(radius->resamples, 200);
  // alpha = 0.9: the 20th smallest, positive only if fewer than 20 are {a,b}.
  options.alpha = 0.9;
  EXPECT_EQ(Epsilon(samples, options), 0.0);
}

TEST(BootstrapMmdRadius, TwoPointsFrequenciesMatchOneHalf) {
  const Eigen::MatrixXd samples = Points({0.0, 1.0});
  const double apart = std::sqrt((1 - std::exp(-0.5)) / 2);
  BootstrapRadiusOptions options;
  options.bandwidth = 1.0;
  options.resamples = kMaxBootstrapResamples;
  options.seed = 7;
  const int zeros = CountAtMost(samples, options, apart / 2);
  const int b = options.resamples;
  // The rest are all the other value: v_(zeros + 1) and v_(B) are both it.
  ASSERT_LT(zeros, b);
  EXPECT_NEAR(OrderStatistic(samples, options, zeros + 1), apart, 1e-15);
  EXPECT_NEAR(OrderStatistic(samples, options, b), apart, 1e-15);
  const double standard_error = std::sqrt(0.25 / b);
  EXPECT_NEAR(static_cast<double>(zeros) / b, 0.5, 4 * standard_error);
}

// N = 3 points at 0, 1, 3 (bandwidth 1) break the symmetry: the 10 multisets
// of 3 draws have 7 distinct MMDs, {a,a,a}, {b,b,b} and {c,c,c} (1/27 each)
// among them, so each index's own frequency shows. Probabilities are the
// multinomial 3!/(c_a! c_b! c_c!) / 27.
TEST(BootstrapMmdRadius, ThreePointsFrequenciesMatchTheMultinomial) {
  const std::vector<double> points = {0.0, 1.0, 3.0};
  struct Value {
    double mmd;
    double probability;
  };
  std::vector<Value> values;
  for (int ca = 0; ca <= 3; ++ca) {
    for (int cb = 0; ca + cb <= 3; ++cb) {
      const int cc = 3 - ca - cb;
      std::vector<double> drawn;
      drawn.insert(drawn.end(), ca, points[0]);
      drawn.insert(drawn.end(), cb, points[1]);
      drawn.insert(drawn.end(), cc, points[2]);
      const double factorial[] = {1, 1, 2, 6};
      const double probability = 6 / (factorial[ca] * factorial[cb] * factorial[cc]) / 27;
      const double mmd = std::sqrt(std::max(0.0, VStatisticMmd2(drawn, points, 1.0)));
      auto same = std::find_if(values.begin(), values.end(),
                               [&](const Value& value) { return std::abs(value.mmd - mmd) < 1e-12; });
      if (same == values.end()) {
        values.push_back({mmd, probability});
      } else {
        same->probability += probability;
      }
    }
  }
  std::sort(values.begin(), values.end(), [](const Value& l, const Value& r) { return l.mmd < r.mmd; });
  ASSERT_EQ(values.size(), 7u);
  EXPECT_NEAR(values.front().probability, 6.0 / 27, 1e-15);  // {a,b,c}: MMD 0

  const Eigen::MatrixXd samples = Points(points);
  BootstrapRadiusOptions options;
  options.bandwidth = 1.0;
  options.resamples = 20000;
  options.seed = 11;
  const int b = options.resamples;
  int below = 0;
  for (size_t v = 0; v < values.size(); ++v) {
    SCOPED_TRACE(v);
    const double upper = v + 1 < values.size() ? 0.5 * (values[v].mmd + values[v + 1].mmd) : kInfinity;
    const int at_most = CountAtMost(samples, options, upper);
    ASSERT_GT(at_most, below);
    // The first and last order statistics of the group are this value.
    EXPECT_NEAR(OrderStatistic(samples, options, below + 1), values[v].mmd, 1e-12);
    EXPECT_NEAR(OrderStatistic(samples, options, at_most), values[v].mmd, 1e-12);
    const double p = values[v].probability;
    EXPECT_NEAR(static_cast<double>(at_most - below) / b, p, 4 * std::sqrt(p * (1 - p) / b));
    below = at_most;
  }
  EXPECT_EQ(below, b);
}

// ---- the quantile's rank ---------------------------------------------------------

// With continuous data the B values are distinct, so equal answers mean the
// same rank and different answers different ranks: alpha = 0.29 (0.29 * 100
// is 28.999999999999996) must take the 71st of 100 like alpha = 0.2905, not
// the 72nd like 0.2895; alpha = 0.7 with B = 10 ((1 - 0.7) * 10 is
// 3.0000000000000004) the 3rd like 0.705, not the 4th like 0.695.
TEST(BootstrapMmdRadius, DecimalAlphaTakesTheCeilingRank) {
  const Eigen::MatrixXd samples = NormalSamples(30, 2, 3);
  BootstrapRadiusOptions options;
  options.bandwidth = 1.0;
  const auto at = [&](int resamples, double alpha) {
    options.resamples = resamples;
    options.alpha = alpha;
    return Epsilon(samples, options);
  };
  EXPECT_EQ(at(100, 0.29), at(100, 0.2905));
  EXPECT_NE(at(100, 0.29), at(100, 0.2895));
  EXPECT_EQ(at(10, 0.7), at(10, 0.705));
  EXPECT_NE(at(10, 0.7), at(10, 0.695));
  // B = 1: the one value, whatever alpha.
  EXPECT_EQ(at(1, 0.999), at(1, 0.001));
}

// ---- determinism -----------------------------------------------------------------

TEST(BootstrapMmdRadius, SeedDeterminesTheAnswer) {
  const Eigen::MatrixXd samples = NormalSamples(50, 2, 5);
  BootstrapRadiusOptions options;  // B = 200, alpha = 0.15, median heuristic
  StatusOr<BootstrapRadius> first = BootstrapMmdRadius(samples, options);
  StatusOr<BootstrapRadius> again = BootstrapMmdRadius(samples, options);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(first->epsilon, again->epsilon);
  EXPECT_GT(first->epsilon, 0.0);
  // The median heuristic over the samples, by its definition.
  std::vector<double> distances;
  for (int i = 0; i < 50; ++i) {
    for (int j = i + 1; j < 50; ++j) distances.push_back((samples.row(i) - samples.row(j)).norm());
  }
  std::sort(distances.begin(), distances.end());
  const size_t half = distances.size() / 2;  // 1225 pairs: odd
  EXPECT_NEAR(first->bandwidth, distances[half], 1e-12);
  options.seed = 2;
  EXPECT_NE(Epsilon(samples, options), first->epsilon);
}

// ---- scaling and Lemma 1 ---------------------------------------------------------

// The bootstrap MMD^2 has mean (1 - mean K)/N, so the radius falls like
// 1/sqrt(N): 16 times the samples, a quarter of the radius. Lemma 1 bounds
// every distribution's MMD, so it is far above.
TEST(BootstrapMmdRadius, ShrinksLikeOneOverSqrtNAndStaysBelowLemma1) {
  BootstrapRadiusOptions options;
  options.bandwidth = 1.0;
  const double small = Epsilon(NormalSamples(50, 2, 17), options);
  const double large = Epsilon(NormalSamples(800, 2, 19), options);
  EXPECT_GE(small / large, 3.0);
  EXPECT_LE(small / large, 5.5);
  for (auto [n, epsilon] : {std::pair{50, small}, std::pair{800, large}}) {
    StatusOr<double> lemma1 = MmdBallRadius(n, options.alpha, 1.0);
    ASSERT_TRUE(lemma1.ok());
    EXPECT_LT(epsilon, *lemma1) << n;
  }
}

// Identical rows with a given bandwidth: every resample is P_N itself.
TEST(BootstrapMmdRadius, IdenticalRowsWithBandwidthGiveZero) {
  BootstrapRadiusOptions options;
  options.bandwidth = 0.5;
  EXPECT_EQ(Epsilon(Points({2.0, 2.0, 2.0}), options), 0.0);
}

// ---- bad input -------------------------------------------------------------------

TEST(BootstrapMmdRadius, EachBadInputNamesItsField) {
  const Eigen::MatrixXd good = NormalSamples(10, 2, 1);
  const auto failure = [](const Eigen::MatrixXd& samples, const BootstrapRadiusOptions& options) {
    StatusOr<BootstrapRadius> result = BootstrapMmdRadius(samples, options);
    EXPECT_FALSE(result.ok());
    if (result.ok()) return std::string("ok");
    EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument) << result.status().ToString();
    return result.status().field();
  };
  const BootstrapRadiusOptions defaults;
  EXPECT_EQ(failure(Points({1.0}), defaults), "/samples");
  EXPECT_EQ(failure(Eigen::MatrixXd(5, 0), defaults), "/samples");
  EXPECT_EQ(failure(Eigen::MatrixXd::Zero(3, kMaxBootstrapColumns + 1), defaults), "/samples");
  EXPECT_EQ(failure(NormalSamples(kMaxMedianHeuristicSamples + 1, 1, 2), defaults), "/samples");
  Eigen::MatrixXd with_nan = good;
  with_nan(3, 1) = kNan;
  EXPECT_EQ(failure(with_nan, defaults), "/samples");
  Eigen::MatrixXd with_infinity = good;
  with_infinity(0, 0) = kInfinity;
  EXPECT_EQ(failure(with_infinity, defaults), "/samples");
  // No bandwidth: identical rows leave the median heuristic no length scale,
  // and rows 1e300 apart one beyond the doubles.
  EXPECT_EQ(failure(Points({2.0, 2.0, 2.0}), defaults), "/samples");
  EXPECT_EQ(failure(Points({-1e300, 1e300}), defaults), "/samples");

  for (int resamples : {0, -1, kMaxBootstrapResamples + 1}) {
    BootstrapRadiusOptions options;
    options.resamples = resamples;
    EXPECT_EQ(failure(good, options), "/resamples") << resamples;
  }
  for (double alpha : {0.0, 1.0, -0.5, kNan, kInfinity}) {
    BootstrapRadiusOptions options;
    options.alpha = alpha;
    EXPECT_EQ(failure(good, options), "/alpha") << alpha;
  }
  // 1e-200: 2 sigma^2 underflows to 0 and k(x, x) would be 0/0; 1e200: it
  // overflows.
  for (double bandwidth : {0.0, -1.0, kNan, kInfinity, 1e-200, 1e200}) {
    BootstrapRadiusOptions options;
    options.bandwidth = bandwidth;
    EXPECT_EQ(failure(good, options), "/bandwidth") << bandwidth;
  }
  // The extremes that are accepted.
  BootstrapRadiusOptions edges;
  edges.resamples = 1;
  edges.alpha = 1e-300;
  edges.bandwidth = 1e-150;
  EXPECT_TRUE(BootstrapMmdRadius(good, edges).ok());
  edges.bandwidth = 1e150;
  edges.alpha = 1 - 1e-16;
  StatusOr<BootstrapRadius> wide = BootstrapMmdRadius(good, edges);
  ASSERT_TRUE(wide.ok());
  EXPECT_EQ(wide->epsilon, 0.0);  // every k is 1: every resample is at distance 0
}

}  // namespace
}  // namespace drc
