// Tests of DrcService's statistics on the request model (no JSON): the
// scenario count, the ball radius (Lemma 1 and the bootstrap) and the MMD,
// against direct sums and double loops over their definitions.
#include "operations/drc_service.h"

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "operations/drc_service_test_support.h"

namespace drc::operations {
namespace {

// ---- statistics ----------------------------------------------------------------------

// P(Binomial(N, 1-p) <= d-1) by the direct sum with binomial coefficients.
double BinomialLowerTail(int n, double p, int d) {
  double sum = 0;
  for (int i = 0; i < d; ++i) {
    double binom = 1;
    for (int k = 0; k < i; ++k) binom = binom * (n - k) / (k + 1);
    sum += binom * std::pow(1 - p, i) * std::pow(p, n - i);
  }
  return sum;
}

TEST(DrcServiceStatistics, ScenarioCountPaperNumbers) {
  DrcService service;
  StatusOr<api::ScenarioCountResponse> response = service.ScenarioCount({0.85, 0.15, 2});
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double simplified = 2 / (1 - 0.85) * ((2 - 1) * std::log(2.0) - std::log(0.15));
  EXPECT_NEAR(simplified, 34.536895539, 1e-8);
  EXPECT_NEAR(response->simplified_bound, simplified, 1e-12);
  EXPECT_EQ(response->simplified, 35);
  int exact = 2;
  while (BinomialLowerTail(exact, 0.85, 2) > 0.15) ++exact;
  EXPECT_EQ(exact, 22);
  EXPECT_EQ(response->exact, exact);
}

TEST(DrcServiceStatistics, ScenarioCountOtherNumbersAgainstDirectSum) {
  DrcService service;
  for (auto [p, beta, d] : {std::tuple{0.9, 0.05, 3}, std::tuple{0.95, 0.01, 5}, std::tuple{0.5, 0.5, 1}}) {
    SCOPED_TRACE(d);
    StatusOr<api::ScenarioCountResponse> response = service.ScenarioCount({p, beta, d});
    ASSERT_TRUE(response.ok()) << response.status().ToString();
    const double simplified = 2 / (1 - p) * ((d - 1) * std::log(2.0) - std::log(beta));
    EXPECT_NEAR(response->simplified_bound, simplified, 1e-9);
    EXPECT_EQ(response->simplified, static_cast<int>(std::ceil(simplified)));
    int exact = d;
    while (BinomialLowerTail(exact, p, d) > beta) ++exact;
    EXPECT_EQ(response->exact, exact);
  }
}

TEST(DrcServiceStatistics, ScenarioCountBadInput) {
  DrcService service;
  ExpectError(service.ScenarioCount({1.0, 0.15, 2}).status(), StatusCode::kInvalidArgument, "/level");
  ExpectError(service.ScenarioCount({0.85, 0.0, 2}).status(), StatusCode::kInvalidArgument, "/beta");
  ExpectError(service.ScenarioCount({0.85, 0.15, 0}).status(), StatusCode::kInvalidArgument, "/dimension");
}

TEST(DrcServiceStatistics, RadiusLemma1) {
  DrcService service;
  api::RadiusRequest request;
  request.n = 34;
  request.alpha = 0.05;
  StatusOr<api::RadiusResponse> response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double expected = std::sqrt(1.0 / 34) + std::sqrt(2 * std::log(1 / 0.05) / 34);
  EXPECT_NEAR(expected, 0.5912837, 1e-7);
  EXPECT_NEAR(response->epsilon, expected, 1e-12);
  EXPECT_NEAR(response->concentration, expected, 1e-12);
  EXPECT_EQ(response->shift_mmd, 0.0);
  EXPECT_EQ(response->method, "lemma1");
  EXPECT_FALSE(response->resamples.has_value());
  EXPECT_FALSE(response->bandwidth.has_value());
  // C = 4 scales both terms by 2.
  request.kernel_bound = 4;
  response = service.Radius(request);
  ASSERT_TRUE(response.ok());
  EXPECT_NEAR(response->epsilon, 2 * expected, 1e-12);
}

// The paper's U-statistic for N == M, Gretton et al. eq. (3) otherwise.
double DirectMmd2(const api::Matrix& x, const api::Matrix& y, double bw) {
  const size_t n = x.size(), m = y.size();
  if (n == m) {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = 0; j < n; ++j) {
        if (i == j) continue;
        sum += Gauss(x[i], x[j], bw) + Gauss(y[i], y[j], bw) - Gauss(x[i], y[j], bw) - Gauss(x[j], y[i], bw);
      }
    }
    return sum / (static_cast<double>(n) * (n - 1));
  }
  double xx = 0, yy = 0, xy = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j)
      if (i != j) xx += Gauss(x[i], x[j], bw);
  for (size_t i = 0; i < m; ++i)
    for (size_t j = 0; j < m; ++j)
      if (i != j) yy += Gauss(y[i], y[j], bw);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < m; ++j) xy += Gauss(x[i], y[j], bw);
  return xx / (static_cast<double>(n) * (n - 1)) + yy / (static_cast<double>(m) * (m - 1)) -
         2 * xy / (static_cast<double>(n) * m);
}


TEST(DrcServiceStatistics, MmdEqualSizesAgainstDoubleLoop) {
  DrcService service;
  StatusOr<api::MmdResponse> response = service.Mmd({kMmdX, kMmdY, 0.7});
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double mmd2 = DirectMmd2(kMmdX, kMmdY, 0.7);
  EXPECT_NEAR(response->mmd2_unbiased, mmd2, 1e-12);
  EXPECT_NEAR(response->mmd, std::sqrt(std::max(0.0, mmd2)), 1e-12);
  EXPECT_EQ(response->bandwidth, 0.7);
}

TEST(DrcServiceStatistics, MmdUnequalSizesAndMedianBandwidth) {
  DrcService service;
  StatusOr<api::MmdResponse> response = service.Mmd({kMmdX, kMmdY3, std::nullopt});
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  api::Matrix pooled = kMmdX;
  pooled.insert(pooled.end(), kMmdY3.begin(), kMmdY3.end());
  const double bw = MedianPairwiseDistance(pooled);
  EXPECT_NEAR(response->bandwidth, bw, 1e-12);
  const double mmd2 = DirectMmd2(kMmdX, kMmdY3, bw);
  EXPECT_NEAR(response->mmd2_unbiased, mmd2, 1e-12);
  EXPECT_NEAR(response->mmd, std::sqrt(std::max(0.0, mmd2)), 1e-12);
}

TEST(DrcServiceStatistics, MmdOfIdenticalSamplesIsNegativeAndClampedMmd) {
  // Same sample twice: sum_{i!=j} [2k(x_i,x_j) - 2k(x_i,x_j)] = 0 for the
  // paper's form, so the estimate is exactly 0.
  DrcService service;
  StatusOr<api::MmdResponse> response = service.Mmd({kMmdX, kMmdX, 1.0});
  ASSERT_TRUE(response.ok());
  EXPECT_NEAR(response->mmd2_unbiased, 0.0, 1e-15);
  EXPECT_NEAR(response->mmd, 0.0, 1e-7);
}

TEST(DrcServiceStatistics, RadiusWithShiftAddsMmd) {
  DrcService service;
  api::RadiusRequest request;
  request.n = 34;
  request.alpha = 0.05;
  request.shift = api::ShiftSpec{kMmdX, kMmdY, 0.7};
  StatusOr<api::RadiusResponse> response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double concentration = std::sqrt(1.0 / 34) + std::sqrt(2 * std::log(20.0) / 34);
  const double shift = std::sqrt(std::max(0.0, DirectMmd2(kMmdX, kMmdY, 0.7)));
  EXPECT_GT(shift, 0);
  EXPECT_NEAR(response->concentration, concentration, 1e-12);
  EXPECT_NEAR(response->shift_mmd, shift, 1e-12);
  EXPECT_NEAR(response->epsilon, concentration + shift, 1e-12);
  // Without a bandwidth: the median heuristic over train.
  request.shift->bandwidth.reset();
  response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_NEAR(response->shift_mmd,
              std::sqrt(std::max(0.0, DirectMmd2(kMmdX, kMmdY, MedianPairwiseDistance(kMmdX)))), 1e-12);
}


// ---- the bootstrap radius --------------------------------------------------------

// Two points 0 and 1 with bandwidth 1: a resample is {0,0} or {1,1} with
// probability 1/4 each, at MMD^2 = (1 - k(0,1))/2 from P_N (1/4 [4] + 1/4
// [2 + 2k] - 2/4 [2 + 2k]), and {0,1} = P_N with probability 1/2. The 170th
// smallest of 200 (alpha = 0.15) is the positive value unless 170 of the 200
// resamples are {0,1}, which does not happen (P < 1e-20).
api::RadiusRequest TwoPointBootstrap() {
  api::RadiusRequest request;
  request.method = "bootstrap";
  request.samples = {{0.0}, {1.0}};
  request.n = 2;
  request.alpha = 0.15;
  request.bandwidth = 1.0;
  return request;
}

TEST(DrcServiceStatistics, RadiusBootstrapTwoPoints) {
  DrcService service;
  StatusOr<api::RadiusResponse> response = service.Radius(TwoPointBootstrap());
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double expected = std::sqrt((1 - std::exp(-0.5)) / 2);
  EXPECT_NEAR(expected, 0.443548, 1e-6);
  EXPECT_NEAR(response->concentration, expected, 1e-15);
  EXPECT_NEAR(response->epsilon, expected, 1e-15);
  EXPECT_EQ(response->shift_mmd, 0.0);
  EXPECT_EQ(response->method, "bootstrap");
  EXPECT_EQ(response->resamples, 200);
  EXPECT_EQ(response->bandwidth, 1.0);
}

TEST(DrcServiceStatistics, RadiusBootstrapWithShiftAddsTheUnbiasedMmd) {
  DrcService service;
  api::RadiusRequest request = TwoPointBootstrap();
  request.shift = api::ShiftSpec{kMmdX, kMmdY, 0.7};
  StatusOr<api::RadiusResponse> response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  const double concentration = std::sqrt((1 - std::exp(-0.5)) / 2);
  const double shift = std::sqrt(std::max(0.0, DirectMmd2(kMmdX, kMmdY, 0.7)));
  EXPECT_NEAR(response->concentration, concentration, 1e-15);
  EXPECT_NEAR(response->shift_mmd, shift, 1e-12);
  EXPECT_NEAR(response->epsilon, concentration + shift, 1e-12);
  EXPECT_EQ(response->bandwidth, 1.0);  // the bootstrap's, not the shift's 0.7
}

// Without a bandwidth, the median heuristic over the samples; equal
// requests give equal answers, and every bootstrap MMD of 4 points at
// bandwidth sigma is at most sqrt(2 (1 - min k)) <= sqrt(2).
TEST(DrcServiceStatistics, RadiusBootstrapMedianBandwidthAndSeed) {
  DrcService service;
  api::RadiusRequest request;
  request.method = "bootstrap";
  request.samples = kMmdX;
  request.n = 4;
  request.alpha = 0.05;
  StatusOr<api::RadiusResponse> first = service.Radius(request);
  StatusOr<api::RadiusResponse> again = service.Radius(request);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(again.ok());
  EXPECT_NEAR(*first->bandwidth, MedianPairwiseDistance(kMmdX), 1e-12);
  EXPECT_EQ(first->epsilon, again->epsilon);
  EXPECT_GT(first->epsilon, 0.0);
  EXPECT_LT(first->epsilon, std::sqrt(2.0));
}

TEST(DrcServiceStatistics, RadiusBootstrapBadInput) {
  DrcService service;
  api::RadiusRequest request = TwoPointBootstrap();
  request.n = 3;
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/n");
  request = TwoPointBootstrap();
  request.samples = {};
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/samples");
  request = TwoPointBootstrap();
  request.resamples = 0;
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/resamples");
  request = TwoPointBootstrap();
  request.bandwidth = 0.0;
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/bandwidth");
  request = TwoPointBootstrap();
  request.alpha = 1.0;
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/alpha");
  request = TwoPointBootstrap();
  request.shift = api::ShiftSpec{kMmdX, {{1.0}, {2.0}}, std::nullopt};
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/shift/test");
  request = TwoPointBootstrap();
  request.method = "bootstrapped";
  ExpectError(service.Radius(request).status(), StatusCode::kInvalidArgument, "/method");
}

// 2e9 multiply-adds (resamples * rows^2) is the most one radius may cost:
// 200 rows allow 50000 resamples and refuse 50001.
TEST(DrcServiceStatistics, RadiusBootstrapWorkIsBounded) {
  DrcService service;
  api::RadiusRequest request;
  request.method = "bootstrap";
  for (int i = 0; i < 200; ++i) request.samples.push_back({0.01 * i, std::sin(i)});
  request.n = 200;
  request.alpha = 0.15;
  request.resamples = 50001;
  ExpectError(service.Radius(request).status(), StatusCode::kResourceExhausted, "/resamples");
  request.resamples = 100000;
  request.samples.resize(5000, {0.0, 0.0});
  request.n = 5000;
  ExpectError(service.Radius(request).status(), StatusCode::kResourceExhausted, "/resamples");
  request.samples.resize(200);
  request.n = 200;
  request.resamples = 50000;
  StatusOr<api::RadiusResponse> response = service.Radius(request);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->resamples, 50000);
}


}  // namespace
}  // namespace drc::operations
