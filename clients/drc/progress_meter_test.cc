#include "clients/drc/progress_meter.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace drc::cli {
namespace {

TEST(ProgressMeter, FormatsRunsElapsedAndTheEstimatedRest) {
  EXPECT_EQ(FormatProgress("kernel", 25, 100, 30), "kernel; 25/100 runs, 0:30 elapsed, about 1:30 left");
  EXPECT_EQ(FormatProgress("x", 0, 10, 4), "x; 0/10 runs, 0:04 elapsed");
  EXPECT_EQ(FormatProgress("x", 10, 10, 65), "x; 10/10 runs, 1:05 elapsed, done");
  EXPECT_EQ(FormatDuration(3725.4), "1:02:05");
  EXPECT_EQ(FormatDuration(59.6), "1:00");
  EXPECT_EQ(FormatDuration(-3), "0:00");
}

// A terminal gets a line once `terminal_interval_seconds` have passed since
// the last, however many runs that took, and always at the last run.
TEST(ProgressMeter, OnATerminalPrintsEveryIntervalAndAtTheEnd) {
  ProgressMeter meter(100, 1000, {.terminal = true, .terminal_interval_seconds = 2});
  EXPECT_FALSE(meter.Update("a", 1, 1000.5));
  EXPECT_FALSE(meter.Update("a", 2, 1001.9));
  std::optional<std::string> line = meter.Update("a", 3, 1002.0);
  ASSERT_TRUE(line);
  EXPECT_EQ(*line, "a; 3/100 runs, 0:02 elapsed, about 1:05 left");
  EXPECT_FALSE(meter.Update("a", 4, 1003.9));  // 1.9 s after the last line
  EXPECT_TRUE(meter.Update("a", 5, 1004.0));
  // A slow run: one line per update once the interval has passed.
  EXPECT_TRUE(meter.Update("a", 6, 1010.0));
  EXPECT_FALSE(meter.Update("a", 99, 1010.1));
  line = meter.Update("a", 100, 1010.2);
  ASSERT_TRUE(line);
  EXPECT_EQ(*line, "a; 100/100 runs, 0:10 elapsed, done");
}

// Into a log: one line per tenth of the runs whatever the clock says.
TEST(ProgressMeter, IntoALogPrintsAtEachTenthOnly) {
  ProgressMeter meter(25, 0, {.terminal = false});
  std::vector<int> printed;
  for (int done = 1; done <= 25; ++done) {
    if (meter.Update("b", done, 1000.0 * done)) printed.push_back(done);
  }
  // ceil(25 k / 10) for k = 1..10.
  EXPECT_EQ(printed, (std::vector<int>{3, 5, 8, 10, 13, 15, 18, 20, 23, 25}));
}

TEST(ProgressMeter, IntoALogAFewRunsGiveOneLineEach) {
  ProgressMeter meter(3, 0, {.terminal = false});
  EXPECT_TRUE(meter.Update("c", 1, 1));
  EXPECT_TRUE(meter.Update("c", 2, 2));
  EXPECT_TRUE(meter.Update("c", 3, 3));
}

TEST(ProgressMeter, AJumpOverSeveralTenthsEarnsOneLine) {
  ProgressMeter meter(100, 0, {.terminal = false});
  EXPECT_FALSE(meter.Update("d", 9, 1));
  EXPECT_TRUE(meter.Update("d", 35, 2));   // tenths 1-3 at once
  EXPECT_FALSE(meter.Update("d", 39, 3));
  EXPECT_TRUE(meter.Update("d", 40, 4));
}

}  // namespace
}  // namespace drc::cli
