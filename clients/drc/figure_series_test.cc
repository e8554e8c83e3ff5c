#include "clients/drc/figure_series.h"

#include <sstream>

#include <gtest/gtest.h>

namespace drc::cli {
namespace {

TEST(FigureSeries, RunCountCountsSharedSettingsOnce) {
  FiguresOptions options;
  options.runs = 2;
  options.trajectory_epsilons = {0.1, 0.2};
  options.trajectory_lambda = 0.1;
  options.grid_lambdas = {0, 0.1};
  options.grid_epsilons = {0.1};
  options.svm_kernel_epsilon = 0;
  // (a) 2, (b) 2, (c) 2; (d) kernel 0.1, 0.2 and scenario at lambda 0.1;
  // the grid's kernel (0.1, 0.1) is (d)'s, so only kernel (0, 0.1) and
  // gradient (0 and 0.1) are new: 6 + 3 + 3 settings of 2 runs.
  EXPECT_EQ(FigureRunCount(options), 24);
  options.svm_kernel_epsilon = 0.1;
  EXPECT_EQ(FigureRunCount(options), 26);
}

TEST(FigureSeries, SharedSettingsRunOnceAndReportProgress) {
  FiguresOptions options;
  options.runs = 1;
  options.steps = 2;
  std::ostringstream error;
  FigureRunner runner(options, 2, error);
  StatusOr<const FigureSeries*> first = runner.Shared(RobustMethodKind::kScenario, 0, 0.1);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  StatusOr<const FigureSeries*> again = runner.Shared(RobustMethodKind::kScenario, 0, 0.1);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*first, *again);
  EXPECT_EQ((*first)->method, "scenario");
  EXPECT_EQ((*first)->scenario_count, 34);
  EXPECT_DOUBLE_EQ((*first)->noise_variance, 0.1);
  ASSERT_EQ((*first)->runs.size(), 1u);
  EXPECT_EQ((*first)->runs[0].states.rows(), 3);
  // One of two runs done: a line (each run is at least a tenth).
  EXPECT_NE(error.str().find("figures: scenario eps 0 lambda 0.1: 1/1 runs; 1/2 runs, "), std::string::npos)
      << error.str();

  StatusOr<ClosedLoopSpec> spec = FigureClosedLoop(options, PaperExperiment{}, RobustMethodKind::kScenario, 0, {});
  ASSERT_TRUE(spec.ok());
  StatusOr<FigureSeries> series = runner.Run(*spec, "2a", RobustMethodKind::kScenario, 0, 0.1);
  ASSERT_TRUE(series.ok());
  EXPECT_DOUBLE_EQ(series->result.satisfaction, (*first)->result.satisfaction);
  EXPECT_NE(error.str().find("figures: 2a scenario eps 0 lambda 0.1: 1/1 runs; 2/2 runs, "), std::string::npos)
      << error.str();
}

}  // namespace
}  // namespace drc::cli
