#include "solvers/robust/scenario_bounds.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace drc {
namespace {

// sum_{i<d} binom(N,i) (1-p)^i p^(N-i) in plain doubles, the binomial
// coefficient built as a product; valid while nothing overflows (N < ~1000).
double DirectTail(int n, double level, int dimension) {
  double sum = 0.0;
  for (int i = 0; i < dimension && i <= n; ++i) {
    double binomial = 1.0;
    for (int k = 1; k <= i; ++k) binomial = binomial * (n - i + k) / k;
    sum += binomial * std::pow(1.0 - level, i) * std::pow(level, n - i);
  }
  return sum;
}

// ln of the same tail via lgamma and log-sum-exp (single-threaded test, so
// lgamma's global state is no concern here).
double LogTail(long long n, double level, int dimension) {
  double largest = -std::numeric_limits<double>::infinity();
  std::vector<double> terms;
  for (int i = 0; i < dimension; ++i) {
    const double term = std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) +
                        i * std::log(1.0 - level) + (n - i) * std::log(level);
    terms.push_back(term);
    largest = std::max(largest, term);
  }
  double sum = 0.0;
  for (double term : terms) sum += std::exp(term - largest);
  return largest + std::log(sum);
}

int BruteForceExact(double level, double beta, int dimension) {
  int n = dimension;
  while (DirectTail(n, level, dimension) > beta) ++n;
  return n;
}

TEST(SimplifiedScenarioBound, PaperNumbers) {
  const auto bound = SimplifiedScenarioBound(0.85, 0.15, 2);
  ASSERT_TRUE(bound.ok());
  EXPECT_NEAR(*bound, 2.0 / 0.15 * (std::log(2.0) - std::log(0.15)), 1e-10);
  EXPECT_NEAR(*bound, 34.536895539277694, 1e-10);
  // d = 1: only the -ln beta term.
  EXPECT_NEAR(*SimplifiedScenarioBound(0.9, 0.01, 1), 2.0 / 0.1 * -std::log(0.01), 1e-10);
}

TEST(ScenarioCounts, PaperNumbers) {
  const auto counts = ScenarioCounts(0.85, 0.15, 2);
  ASSERT_TRUE(counts.ok());
  EXPECT_NEAR(counts->simplified_bound, 34.536895539277694, 1e-10);
  EXPECT_EQ(counts->simplified, 35);
  EXPECT_EQ(counts->exact, 22);
  // 22 is the boundary: tail(21) = 0.1550 > 0.15 >= tail(22) = 0.1367.
  EXPECT_NEAR(DirectTail(21, 0.85, 2), 0.15503812433805736, 1e-12);
  EXPECT_NEAR(DirectTail(22, 0.85, 2), 0.13672424590062432, 1e-12);
}

TEST(ExactScenarioBound, MatchesBruteForce) {
  struct Case {
    double level, beta;
    int dimension;
  };
  for (const Case& c :
       {Case{0.85, 0.15, 2}, Case{0.9, 0.05, 3}, Case{0.95, 0.01, 5}, Case{0.5, 0.4, 1},
        Case{0.99, 0.1, 4}, Case{0.6, 0.3, 10}, Case{0.7, 0.9, 6}}) {
    const auto exact = ExactScenarioBound(c.level, c.beta, c.dimension);
    ASSERT_TRUE(exact.ok());
    EXPECT_EQ(*exact, BruteForceExact(c.level, c.beta, c.dimension))
        << c.level << " " << c.beta << " " << c.dimension;
    EXPECT_GE(*exact, c.dimension);
  }
  // Numbers computed separately (Python, exact binomials): 61, 229, 667.
  EXPECT_EQ(*ExactScenarioBound(0.9, 0.05, 3), 61);
  EXPECT_EQ(*ExactScenarioBound(0.95, 0.01, 5), 229);
  EXPECT_EQ(*ExactScenarioBound(0.99, 0.1, 4), 667);
}

TEST(ExactScenarioBound, AnswerCanBeTheDimension) {
  // tail(d) = 1 - (1-p)^d: with p = 0.1, d = 1 it is 0.1 <= 0.5.
  EXPECT_EQ(*ExactScenarioBound(0.1, 0.5, 1), 1);
  EXPECT_EQ(*ExactScenarioBound(0.1, 0.5, 3), 3);  // 1 - 0.9^3 = 0.271
}

TEST(ExactScenarioBound, TailDecreasesInN) {
  // The monotonicity the bisection relies on, on a sample of N >= d.
  for (int n = 10; n < 400; n += 13) {
    EXPECT_GT(LogTail(n, 0.97, 10), LogTail(n + 1, 0.97, 10));
  }
}

TEST(ExactScenarioBound, LargeCaseDoesNotOverflow) {
  // Here the terms are products like binom(N, 49) ~ 1e183 times p^N ~ 1e-45;
  // slightly larger cases overflow plain doubles, the log-space tail does not. 104631 is confirmed
  // by a 60-digit decimal evaluation: tail(104631) = 0.99998e-9, tail(104630) = 1.00052e-9.
  const auto exact = ExactScenarioBound(0.999, 1e-9, 50);
  ASSERT_TRUE(exact.ok());
  EXPECT_EQ(*exact, 104631);
  EXPECT_LE(LogTail(*exact, 0.999, 50), std::log(1e-9));
  EXPECT_GT(LogTail(*exact - 1, 0.999, 50), std::log(1e-9));
  const auto counts = ScenarioCounts(0.999, 1e-9, 50);
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ(counts->simplified, 109375);  // ceil(109374.955...)
  EXPECT_LT(counts->exact, counts->simplified);
}

TEST(ExactScenarioBound, SearchCap) {
  // N ~ 2e10 for p = 1 - 1e-9: far past the cap.
  const auto too_large = ExactScenarioBound(1.0 - 1e-9, 1e-9, 3);
  ASSERT_FALSE(too_large.ok());
  EXPECT_EQ(too_large.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(ExactScenarioBound(0.5, 0.5, kMaxExactScenarioCount + 1).status().code(),
            StatusCode::kResourceExhausted);
  EXPECT_EQ(ScenarioCounts(1.0 - 1e-9, 1e-9, 3).status().code(), StatusCode::kResourceExhausted);
}

TEST(ScenarioBounds, Errors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    double level, beta;
    int dimension;
    const char* field;
  };
  for (const Case& c :
       {Case{0.0, 0.1, 2, "/level"}, Case{1.0, 0.1, 2, "/level"}, Case{-0.2, 0.1, 2, "/level"},
        Case{nan, 0.1, 2, "/level"}, Case{0.9, 0.0, 2, "/beta"}, Case{0.9, 1.0, 2, "/beta"},
        Case{0.9, nan, 2, "/beta"}, Case{0.9, 0.1, 0, "/dimension"},
        Case{0.9, 0.1, -4, "/dimension"}}) {
    const auto simplified = SimplifiedScenarioBound(c.level, c.beta, c.dimension);
    const auto exact = ExactScenarioBound(c.level, c.beta, c.dimension);
    const auto counts = ScenarioCounts(c.level, c.beta, c.dimension);
    ASSERT_FALSE(simplified.ok());
    ASSERT_FALSE(exact.ok());
    ASSERT_FALSE(counts.ok());
    EXPECT_EQ(simplified.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(simplified.status().field(), c.field);
    EXPECT_EQ(exact.status().field(), c.field);
    EXPECT_EQ(counts.status().field(), c.field);
  }
}

}  // namespace
}  // namespace drc
