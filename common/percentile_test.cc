#include "common/percentile.h"

#include <gtest/gtest.h>

namespace drc {
namespace {

TEST(Percentile, NearestRankByHand) {
  // Sorted: 1 2 3 4 5 6 7 8 9 10. p50: rank ceil(5) = 5 -> 5; p99: rank
  // ceil(9.9) = 10 -> 10; p10: rank 1 -> 1; p0 clamps to the smallest.
  const std::vector<double> values = {7, 3, 10, 1, 5, 2, 9, 4, 8, 6};
  EXPECT_EQ(Percentile(values, 0.5), 5);
  EXPECT_EQ(Percentile(values, 0.99), 10);
  EXPECT_EQ(Percentile(values, 0.1), 1);
  EXPECT_EQ(Percentile(values, 0.0), 1);
  EXPECT_EQ(Percentile(values, 1.0), 10);
  EXPECT_EQ(Percentile({}, 0.5), 0);
  EXPECT_EQ(Percentile({4.5}, 0.99), 4.5);
}

}  // namespace
}  // namespace drc
