#include "clients/drc/figure_csv.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace drc::cli {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path TempPath(const std::string& name) {
  return fs::path(testing::TempDir()) / (name + "_" + std::to_string(getpid()) + ".csv");
}

TEST(FigureCsv, NumbersKeepFifteenDigits) {
  EXPECT_EQ(FigureNumber(0.1), "0.1");
  EXPECT_EQ(FigureNumber(1.0 / 3), "0.333333333333333");
  EXPECT_EQ(FigureNumber(-3), "-3");
}

TEST(FigureCsv, TrajectoryRowsPerSeriesRunAndStep) {
  FigureSeries series;
  series.method = "kernel";
  series.epsilon = 0.2;
  series.lambda = 0.1;
  ClosedLoopRun run;
  run.states = (Eigen::MatrixXd(2, 2) << 10, 0, 9.5, -1).finished();
  run.nominal = (Eigen::MatrixXd(2, 2) << 10, 0, 9.25, -0.5).finished();
  series.runs = {run};
  const fs::path path = TempPath("trajectory");
  ASSERT_TRUE(WriteTrajectoryCsv(path, "panel", {&series, &series}));
  EXPECT_EQ(ReadAll(path),
            "panel,method,epsilon,lambda,run,step,x1,x2,z1,z2\n"
            "0,kernel,0.2,0.1,0,0,10,0,10,0\n"
            "0,kernel,0.2,0.1,0,1,9.5,-1,9.25,-0.5\n"
            "1,kernel,0.2,0.1,0,0,10,0,10,0\n"
            "1,kernel,0.2,0.1,0,1,9.5,-1,9.25,-0.5\n");
  fs::remove(path);
  EXPECT_FALSE(WriteTrajectoryCsv(fs::path(testing::TempDir()) / "no such dir" / "x.csv", "panel", {&series}));
}

TEST(FigureCsv, LinearBandsKeepTheUntightenedBounds) {
  const fs::path path = TempPath("bands");
  ASSERT_TRUE(WriteLinearBandsCsv(path, {{1, 2.5, 2.25, -2.5, -2.25}}));
  EXPECT_EQ(ReadAll(path),
            "step,upper_bound,scenario_upper,kernel_upper,lower_bound,scenario_lower,kernel_lower\n"
            "1,3,2.5,2.25,-3,-2.5,-2.25\n");
  fs::remove(path);
}

TEST(FigureCsv, GridAndSummaryRowsCarryTheResult) {
  FigureSeries series;
  series.method = "gradient";
  series.epsilon = 0.05;
  series.lambda = 0.1;
  series.scenario_count = 34;
  series.noise_variance = 0.1;
  series.result.satisfaction = 0.75;
  series.result.standard_error = 0.125;
  series.result.mean_cost = 400.5;
  series.result.failed_steps = 2;
  series.result.runs = 3;
  series.result.steps = 20;
  const fs::path grid = TempPath("grid"), summary = TempPath("summary");
  ASSERT_TRUE(WriteSatisfactionGridCsv(grid, {{&series, 2, 1}}));
  EXPECT_EQ(ReadAll(grid),
            "method,lambda,epsilon,lambda_index,epsilon_index,satisfaction,standard_error,mean_cost,failed_steps,runs,"
            "steps\ngradient,0.1,0.05,2,1,0.75,0.125,400.5,2,3,20\n");
  ASSERT_TRUE(WriteSummaryCsv(summary, {{"2d", &series}}));
  EXPECT_EQ(ReadAll(summary),
            "figure,method,epsilon,lambda,scenario_count,noise_variance,satisfaction,standard_error,mean_cost,"
            "failed_steps,runs,steps\n2d,gradient,0.05,0.1,34,0.1,0.75,0.125,400.5,2,3,20\n");
  fs::remove(grid);
  fs::remove(summary);
}

}  // namespace
}  // namespace drc::cli
