#pragma once

// How many scenarios the scenario approach needs so that, with confidence
// 1 - beta, the scenario solution satisfies the chance constraint with
// probability >= level (Campi & Garatti 2011, Theorem 2.1, and the simplified
// bound of Hewing et al. 2020 quoted in the paper, eq. stat_guarantee_scen).

#include "common/status.h"

namespace drc {

/// The largest scenario count ExactScenarioBound searches; beyond it the
/// bound fails rather than run for a long time.
inline constexpr int kMaxExactScenarioCount = 10'000'000;

/// Both scenario counts for one (level, beta, dimension).
struct ScenarioCount {
  double simplified_bound;  ///< 2/(1-p) ((d-1) ln 2 - ln beta), not rounded.
  int simplified;           ///< ceil(simplified_bound): the smallest integer N meeting it.
  int exact;                ///< ExactScenarioBound: the smallest N of Campi-Garatti.
};

/// The simplified bound N >= 2/(1-p) ((d-1) ln 2 - ln beta) for satisfaction
/// level p = `level`, confidence parameter `beta` and d = `dimension`
/// decision variables (support constraints). p = 0.85, beta = 0.15, d = 2
/// gives 34.54 (the paper truncates to 34; 35 is the smallest integer that
/// satisfies it). Fails at "/level" or "/beta" unless in (0, 1), at
/// "/dimension" for d < 1.
StatusOr<double> SimplifiedScenarioBound(double level, double beta, int dimension);

/// The exact bound: the smallest N >= d with
///   sum_{i=0}^{d-1} binom(N, i) (1-p)^i p^(N-i) <= beta,
/// i.e. P(Binomial(N, 1-p) <= d-1) <= beta. The terms are summed in log space
/// so large N never overflows. The tail is non-increasing in N (adding a
/// trial can only move mass upward), strictly for N >= d-1, so the search
/// doubles N and then bisects. p = 0.85, beta = 0.15, d = 2 gives 22. Fails
/// as SimplifiedScenarioBound, and with resource exhausted when the answer
/// exceeds kMaxExactScenarioCount.
StatusOr<int> ExactScenarioBound(double level, double beta, int dimension);

/// Both bounds. Fails as ExactScenarioBound, or with resource exhausted when
/// the simplified count does not fit in an int.
StatusOr<ScenarioCount> ScenarioCounts(double level, double beta, int dimension);

}  // namespace drc
