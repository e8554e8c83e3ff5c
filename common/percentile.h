#pragma once

#include <vector>

namespace drc {

/// The nearest-rank percentile: the smallest value with at least
/// `fraction` (0..1] of `values` at or below it; 0 for no values. Used for
/// solve-time and latency p50/p99 everywhere, so figures compare.
double Percentile(std::vector<double> values, double fraction);

}  // namespace drc
