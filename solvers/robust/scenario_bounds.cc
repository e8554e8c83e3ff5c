#include "solvers/robust/scenario_bounds.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <string>

namespace drc {
namespace {

Status ValidateBoundInputs(double level, double beta, int dimension) {
  if (!(level > 0.0 && level < 1.0)) return Status::Invalid("/level", "level must be in (0, 1)");
  if (!(beta > 0.0 && beta < 1.0)) return Status::Invalid("/beta", "beta must be in (0, 1)");
  if (dimension < 1) return Status::Invalid("/dimension", "dimension must be >= 1");
  return Status();
}

// ln P(Binomial(n, 1-p) <= d-1). The log terms follow the recurrence
// t_{i+1} = t_i + ln((n-i)/(i+1)) + ln((1-p)/p) from t_0 = n ln p instead of
// calling lgamma, which in glibc writes the global `signgam` and so races
// between worker threads; it is also exact to a few ulps for every n.
double LogBinomialLowerTail(long long n, double log_level, double log_violation, int dimension) {
  const long long last = std::min<long long>(dimension - 1, n);
  double term = static_cast<double>(n) * log_level;
  double largest = term;
  // Two passes (terms, then their log-sum-exp) would need O(d) memory; the
  // running rescaled sum keeps it O(1).
  double scaled_sum = 1.0;  // sum of exp(t_i - largest) so far
  for (long long i = 0; i < last; ++i) {
    term += std::log(static_cast<double>(n - i)) - std::log(static_cast<double>(i + 1)) +
            log_violation - log_level;
    if (term > largest) {
      scaled_sum = scaled_sum * std::exp(largest - term) + 1.0;
      largest = term;
    } else {
      scaled_sum += std::exp(term - largest);
    }
  }
  return largest + std::log(scaled_sum);
}

}  // namespace

StatusOr<double> SimplifiedScenarioBound(double level, double beta, int dimension) {
  DRC_RETURN_IF_ERROR(ValidateBoundInputs(level, beta, dimension));
  return 2.0 / (1.0 - level) *
         (static_cast<double>(dimension - 1) * std::log(2.0) - std::log(beta));
}

StatusOr<int> ExactScenarioBound(double level, double beta, int dimension) {
  DRC_RETURN_IF_ERROR(ValidateBoundInputs(level, beta, dimension));
  const Status too_many(
      StatusCode::kResourceExhausted,
      "exact scenario bound exceeds " + std::to_string(kMaxExactScenarioCount) + " scenarios");
  // For N < d the tail is the whole distribution, 1 > beta, so N >= d.
  if (dimension > kMaxExactScenarioCount) return too_many;

  const double log_level = std::log(level);
  const double log_violation = std::log1p(-level);  // ln(1-p) without cancellation
  const double log_beta = std::log(beta);
  auto meets = [&](long long n) {
    return LogBinomialLowerTail(n, log_level, log_violation, dimension) <= log_beta;
  };

  long long low = dimension;  // invariant: the answer is >= low
  if (meets(low)) return dimension;
  // Doubling then bisection is valid because the tail is non-increasing in N.
  long long high = low;
  while (!meets(high)) {
    if (high >= kMaxExactScenarioCount) return too_many;
    low = high + 1;
    high = std::min<long long>(2 * high, kMaxExactScenarioCount);
  }
  // meets(high) holds and every N < low fails.
  while (low < high) {
    const long long middle = low + (high - low) / 2;
    if (meets(middle)) {
      high = middle;
    } else {
      low = middle + 1;
    }
  }
  return static_cast<int>(high);
}

StatusOr<ScenarioCount> ScenarioCounts(double level, double beta, int dimension) {
  StatusOr<double> simplified = SimplifiedScenarioBound(level, beta, dimension);
  if (!simplified.ok()) return simplified.status();
  StatusOr<int> exact = ExactScenarioBound(level, beta, dimension);
  if (!exact.ok()) return exact.status();
  const double rounded = std::ceil(*simplified);
  if (!(rounded <= static_cast<double>(INT_MAX))) {
    return Status(StatusCode::kResourceExhausted, "simplified scenario bound exceeds int range");
  }
  ScenarioCount count;
  count.simplified_bound = *simplified;
  count.simplified = static_cast<int>(rounded);
  count.exact = *exact;
  return count;
}

}  // namespace drc
