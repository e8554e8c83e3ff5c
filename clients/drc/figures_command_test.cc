#include "clients/drc/figures_command.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "clients/drc/drc_command.h"
#include "clients/drc/experiment_command.h"
#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::cli {
namespace {

namespace fs = std::filesystem;

std::vector<std::vector<std::string>> ReadCsv(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream stream(line);
    std::string cell;
    while (std::getline(stream, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

bool GnuplotOnPath() {
  const char* path = std::getenv("PATH");
  std::stringstream directories(path ? path : "");
  std::string directory;
  while (std::getline(directories, directory, ':')) {
    if (access((fs::path(directory) / "gnuplot").c_str(), X_OK) == 0) return true;
  }
  return false;
}

// A small grid: one kernel radius shared by both figures, so the kernel's
// expensive solves run once, and few steps.
FiguresOptions SmallOptions(const fs::path& dir) {
  FiguresOptions options;
  options.out_dir = dir.string();
  options.runs = 1;
  options.steps = 4;
  options.seed = 3;
  options.trajectory_epsilons = {0.1};
  options.trajectory_lambda = 0.1;
  options.grid_lambdas = {0.1};
  options.grid_epsilons = {0.1};
  return options;
}

std::vector<ClosedLoopRun> DirectRuns(RobustMethodKind method, double epsilon, ClosedLoopResult* result) {
  PaperExperiment experiment;
  experiment.method = method;
  experiment.epsilon = epsilon;
  experiment.lambda = 0.1;
  experiment.runs = 1;
  experiment.steps = 4;
  experiment.seed = 3;
  std::vector<ClosedLoopRun> runs;
  StatusOr<ClosedLoopResult> evaluated = EvaluateClosedLoop(*BuildPaperClosedLoop(experiment), {}, &runs);
  EXPECT_TRUE(evaluated.ok());
  if (evaluated.ok()) *result = *evaluated;
  return runs;
}

TEST(FiguresCommand, WritesCsvsMatchingTheLibraryAndPngs) {
  // The quote checks that the directory is escaped inside the gnuplot script.
  const fs::path dir = fs::path(testing::TempDir()) / ("drc figures it's " + std::to_string(getpid())) / "out";
  fs::remove_all(dir.parent_path());
  std::ostringstream output, error;
  const bool gnuplot = GnuplotOnPath();
  const int code = WriteFigures(SmallOptions(dir), output, error);
  ASSERT_EQ(code, gnuplot ? kExitOk : kExitFailure) << error.str();

  const auto trajectories = ReadCsv(dir / "trajectories.csv");
  ASSERT_EQ(trajectories.size(), 1u + 2 * 1 * 5);  // header + 2 panels x 1 run x (T + 1)
  EXPECT_EQ(trajectories[0], (std::vector<std::string>{"panel", "method", "epsilon", "lambda", "run", "step", "x1",
                                                       "x2", "z1", "z2"}));
  ClosedLoopResult kernel_result, scenario_result, gradient_result;
  const auto kernel = DirectRuns(RobustMethodKind::kKernel, 0.1, &kernel_result);
  const auto scenario = DirectRuns(RobustMethodKind::kScenario, 0, &scenario_result);
  DirectRuns(RobustMethodKind::kGradient, 0.1, &gradient_result);
  ASSERT_EQ(kernel.size(), 1u);
  ASSERT_EQ(scenario.size(), 1u);
  for (size_t i = 1; i < trajectories.size(); ++i) {
    const auto& row = trajectories[i];
    ASSERT_EQ(row.size(), 10u);
    const bool is_kernel = row[0] == "0";
    EXPECT_EQ(row[1], is_kernel ? "kernel" : "scenario");
    const ClosedLoopRun& run = is_kernel ? kernel[0] : scenario[0];
    const int k = std::stoi(row[5]);
    EXPECT_EQ(k, static_cast<int>((i - 1) % 5));
    EXPECT_NEAR(std::stod(row[6]), run.states(k, 0), 1e-12 * (1 + std::abs(run.states(k, 0))));
    EXPECT_NEAR(std::stod(row[7]), run.states(k, 1), 1e-12 * (1 + std::abs(run.states(k, 1))));
    EXPECT_NEAR(std::stod(row[8]), run.nominal(k, 0), 1e-12 * (1 + std::abs(run.nominal(k, 0))));
    EXPECT_NEAR(std::stod(row[9]), run.nominal(k, 1), 1e-12 * (1 + std::abs(run.nominal(k, 1))));
  }

  const auto grid = ReadCsv(dir / "satisfaction_grid.csv");
  ASSERT_EQ(grid.size(), 3u);  // header + 2 methods x 1 lambda x 1 eps
  EXPECT_EQ(grid[0], (std::vector<std::string>{"method", "lambda", "epsilon", "lambda_index", "epsilon_index",
                                               "satisfaction", "standard_error", "mean_cost", "failed_steps", "runs",
                                               "steps"}));
  EXPECT_EQ(grid[1][0], "kernel");
  EXPECT_EQ(grid[2][0], "gradient");
  EXPECT_DOUBLE_EQ(std::stod(grid[1][5]), kernel_result.satisfaction);
  EXPECT_DOUBLE_EQ(std::stod(grid[2][5]), gradient_result.satisfaction);
  EXPECT_NEAR(std::stod(grid[1][7]), kernel_result.mean_cost, 1e-12 * kernel_result.mean_cost);
  EXPECT_NEAR(std::stod(grid[2][7]), gradient_result.mean_cost, 1e-12 * gradient_result.mean_cost);
  EXPECT_EQ(grid[1][10], "4");

  EXPECT_NE(output.str().find((dir / "trajectories.csv").string()), std::string::npos);
  EXPECT_NE(error.str().find("figures: kernel eps 0.1 lambda 0.1: 1/1 runs"), std::string::npos);
  if (gnuplot) {
    for (const char* name : {"trajectories.png", "satisfaction_grid.png"}) {
      std::ifstream png(dir / name, std::ios::binary);
      char signature[8] = {};
      png.read(signature, 8);
      EXPECT_EQ(std::string(signature, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
      EXPECT_NE(output.str().find((dir / name).string()), std::string::npos);
    }
  }
  fs::remove_all(dir.parent_path());
}

TEST(FiguresCommand, MissingGnuplotStillWritesCsvsAndFails) {
  const fs::path dir = fs::path(testing::TempDir()) / ("drc_figures_nognuplot_" + std::to_string(getpid()));
  FiguresOptions options = SmallOptions(dir);
  options.trajectory_epsilons = {};  // scenario only: cheap
  options.grid_lambdas = {};
  options.gnuplot = "drc-no-such-gnuplot";
  std::ostringstream output, error;
  EXPECT_EQ(WriteFigures(options, output, error), kExitFailure);
  EXPECT_NE(error.str().find("drc-no-such-gnuplot not found"), std::string::npos) << error.str();
  EXPECT_EQ(ReadCsv(dir / "trajectories.csv").size(), 1u + 5);
  EXPECT_EQ(ReadCsv(dir / "satisfaction_grid.csv").size(), 1u);
  EXPECT_FALSE(fs::exists(dir / "trajectories.png"));
  fs::remove_all(dir);
}

TEST(FiguresCommand, BadArgumentsExitTwo) {
  const std::vector<std::vector<std::string>> cases = {
      {"figures"},
      {"figures", "--runs", "2"},
      {"figures", "--out"},
      {"figures", "--out", "/tmp/x", "--runs", "0"},
      {"figures", "--out", "/tmp/x", "--runs", "1.5"},
      {"figures", "--out", "/tmp/x", "--seed", "-1"},
      {"figures", "--out", "/tmp/x", "--bogus", "1"},
      {"figures", "--out", "/tmp/a\nb"},
  };
  for (const auto& arguments : cases) {
    std::ostringstream output, error;
    EXPECT_EQ(RunExperimentCommand(arguments, output, error), kExitBadInput) << arguments.back();
    EXPECT_NE(error.str().find("usage: drc experiment figures"), std::string::npos);
  }
}

}  // namespace
}  // namespace drc::cli
