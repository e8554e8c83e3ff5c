#include "clients/drc/figures_command.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>

#include "clients/drc/drc_command.h"
#include "clients/drc/experiment_command.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/learning/svm_training.h"
#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/dare.h"
#include "solvers/mpc/error_scenarios.h"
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
  options.svm_kernel_epsilon = 0;  // the SVM's Kernel DRC solves are the slowest part
  options.svm_grid_points = 5;
  return options;
}

// The paper's closed loop of the small options with `constraints` (C_exp
// when empty) under `method`, built here rather than by the command.
ClosedLoopSpec SmallSpec(RobustMethodKind method, double epsilon,
                         const std::vector<std::shared_ptr<const UncertainConstraint>>& constraints,
                         PaperExperiment experiment = {}) {
  experiment.method = method;
  experiment.epsilon = epsilon;
  experiment.runs = 1;
  experiment.steps = 4;
  experiment.seed = 3;
  ClosedLoopSpec spec = *BuildPaperClosedLoop(experiment);
  if (!constraints.empty()) {
    RobustMethod robust;
    robust.kind = method;
    robust.epsilon = epsilon;
    spec.controller.constraints.clear();
    for (const auto& constraint : constraints) spec.controller.constraints.push_back({constraint, robust});
  }
  return spec;
}

// Every row of a trajectory CSV's `series` equals run 0 of `spec`.
void ExpectSeriesIsRun(const std::vector<std::vector<std::string>>& rows, const std::string& series,
                       const ClosedLoopSpec& spec) {
  StatusOr<ClosedLoopRun> run = SimulateClosedLoopRun(spec, 0);
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  int matched = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    if (rows[i][0] != series) continue;
    const int k = std::stoi(rows[i][5]);
    EXPECT_EQ(k, matched);
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(std::stod(rows[i][6 + c]), run->states(k, c), 1e-9 * (1 + std::abs(run->states(k, c))));
      EXPECT_NEAR(std::stod(rows[i][8 + c]), run->nominal(k, c), 1e-9 * (1 + std::abs(run->nominal(k, c))));
    }
    ++matched;
  }
  EXPECT_EQ(matched, 5) << "series " << series;
}

// The offline scenarios the command's bands are drawn from: the documented
// recipe, sampled here through the DARE's closed loop.
ErrorScenarios BandScenarios(const ClosedLoopSpec& spec) {
  const DareSolution gains = *SolveDare(spec.controller.system, spec.controller.cost);
  return *ErrorScenarios::Sample(gains.closed_loop, spec.noise,
                                 ErrorScenarioOptions{spec.scenario_count, spec.steps + spec.controller.horizon, 3});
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

  // (a) C_lin as two linear constraints.
  const std::vector<std::shared_ptr<const UncertainConstraint>> linear = {
      *LinearConstraint::Create(Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 1), 3),
      *LinearConstraint::Create(Eigen::Vector2d(0, -1), Eigen::Vector2d(0, -1), 3)};
  const auto linear_rows = ReadCsv(dir / "figure2a_linear.csv");
  ASSERT_EQ(linear_rows.size(), 1u + 2 * 5);  // header + 2 series x 1 run x (T + 1)
  EXPECT_EQ(linear_rows[0], (std::vector<std::string>{"series", "method", "epsilon", "lambda", "run", "step", "x1",
                                                      "x2", "z1", "z2"}));
  EXPECT_EQ(linear_rows[1][1], "scenario");
  EXPECT_EQ(linear_rows[6][1], "kernel");
  EXPECT_EQ(linear_rows[6][2], "0.1");
  ExpectSeriesIsRun(linear_rows, "0", SmallSpec(RobustMethodKind::kScenario, 0, linear));
  ExpectSeriesIsRun(linear_rows, "1", SmallSpec(RobustMethodKind::kKernel, 0.1, linear));
  // The scenario bands are max_j of e2^j(t) (upper) and of -e2^j(t) (lower).
  const auto bands = ReadCsv(dir / "figure2a_tightening.csv");
  ASSERT_EQ(bands.size(), 1u + 4);  // header + t = 1..T
  EXPECT_EQ(bands[0], (std::vector<std::string>{"step", "upper_bound", "scenario_upper", "kernel_upper", "lower_bound",
                                                "scenario_lower", "kernel_lower"}));
  const ErrorScenarios linear_scenarios = BandScenarios(SmallSpec(RobustMethodKind::kScenario, 0, linear));
  for (int t = 1; t <= 4; ++t) {
    const auto& row = bands[static_cast<size_t>(t)];
    ASSERT_EQ(row.size(), 7u);
    EXPECT_EQ(std::stoi(row[0]), t);
    EXPECT_EQ(std::stod(row[1]), 3);
    EXPECT_EQ(std::stod(row[4]), -3);
    double largest = -1e300, smallest = 1e300;
    for (Eigen::Index j = 0; j < linear_scenarios.At(t).rows(); ++j) {
      largest = std::max(largest, linear_scenarios.At(t)(j, 1));
      smallest = std::min(smallest, linear_scenarios.At(t)(j, 1));
    }
    EXPECT_NEAR(std::stod(row[2]), 3 - largest, 1e-12);
    EXPECT_NEAR(std::stod(row[5]), -3 - smallest, 1e-12);
    // Kernel DRC tightens further than the scenarios, on both sides.
    EXPECT_LT(std::stod(row[3]), std::stod(row[2]));
    EXPECT_GT(std::stod(row[6]), std::stod(row[5]));
  }

  // (b) the SVM learned from the documented data set.
  const SvmDataset dataset = *ArtificialSvmDataset(ArtificialSvmDatasetOptions{});
  const std::shared_ptr<const SvmConstraint> svm =
      *TrainSvmConstraint(dataset.samples, dataset.labels, SvmTrainingOptions{});
  const auto svm_rows = ReadCsv(dir / "figure2b_svm.csv");
  ASSERT_EQ(svm_rows.size(), 1u + 2 * 5);  // scenario and rkhs_norm; kernel is off
  EXPECT_EQ(svm_rows[6][1], "rkhs_norm");
  EXPECT_EQ(svm_rows[6][2], "0.05");
  ExpectSeriesIsRun(svm_rows, "0", SmallSpec(RobustMethodKind::kScenario, 0, {svm}));
  ExpectSeriesIsRun(svm_rows, "1", SmallSpec(RobustMethodKind::kRkhsNorm, 0.05, {svm}));
  const auto svm_grid = ReadCsv(dir / "figure2b_svm_grid.csv");
  ASSERT_EQ(svm_grid.size(), 1u + 5 * 5 + 4);  // header, 5 x 5 values, a blank line between x1 blocks
  EXPECT_EQ(svm_grid[0], (std::vector<std::string>{"x1", "x2", "constraint"}));
  int values = 0;
  for (size_t i = 1; i < svm_grid.size(); ++i) {
    if (svm_grid[i].empty()) {
      EXPECT_EQ(values % 5, 0) << "a blank line ends each block of constant x1";
      continue;
    }
    const double x1 = std::stod(svm_grid[i][0]), x2 = std::stod(svm_grid[i][1]);
    EXPECT_DOUBLE_EQ(x1, -4 + 16.0 * (values / 5) / 4);
    EXPECT_DOUBLE_EQ(x2, -6 + 9.0 * (values % 5) / 4);
    EXPECT_NEAR(std::stod(svm_grid[i][2]), svm->Eval(Eigen::Vector2d(x1, x2), Eigen::Vector2d::Zero()), 1e-12);
    ++values;
  }
  EXPECT_EQ(values, 25);
  const auto dataset_rows = ReadCsv(dir / "figure2b_svm_dataset.csv");
  ASSERT_EQ(dataset_rows.size(), 1u + 600);
  for (size_t i = 1; i < dataset_rows.size(); ++i) {
    EXPECT_EQ(std::stoi(dataset_rows[i][2]), ArtificialSvmLabel(std::stod(dataset_rows[i][0]), std::stod(dataset_rows[i][1])));
  }

  // (c) no shift, 5 scenarios, noise 0.2 I, Kernel DRC at the Lemma 1 radius.
  const double lemma_radius = std::sqrt(1.0 / 5) + std::sqrt(2 * std::log(1 / 0.15) / 5);
  const auto small_rows = ReadCsv(dir / "figure2c_small_samples.csv");
  ASSERT_EQ(small_rows.size(), 1u + 2 * 5);
  EXPECT_EQ(small_rows[6][1], "kernel");
  EXPECT_NEAR(std::stod(small_rows[6][2]), lemma_radius, 1e-12);
  EXPECT_EQ(small_rows[6][3], "0");
  PaperExperiment small;
  small.lambda = 0;
  small.scenario_count = 5;
  small.noise_variance = 0.2;
  ExpectSeriesIsRun(small_rows, "0", SmallSpec(RobustMethodKind::kScenario, 0, {}, small));
  const ErrorScenarios small_scenarios = BandScenarios(SmallSpec(RobustMethodKind::kScenario, 0, {}, small));
  ASSERT_EQ(small_scenarios.count(), 5);
  const auto small_bands = ReadCsv(dir / "figure2c_tightening.csv");
  ASSERT_EQ(small_bands.size(), 1u + 33);
  EXPECT_EQ(small_bands[0], (std::vector<std::string>{"x1", "boundary_x2", "scenario_x2", "kernel_x2"}));
  for (size_t i = 1; i < small_bands.size(); ++i) {
    const double x1 = std::stod(small_bands[i][0]);
    EXPECT_NEAR(std::stod(small_bands[i][1]), -5 + std::exp(0.1 * x1), 1e-12);
    double tightened = -1e300;  // max_j C_exp((x1, 0), e^j(T)), the x2 where the scenario counterpart is 0
    for (Eigen::Index j = 0; j < 5; ++j) {
      const Eigen::RowVectorXd e = small_scenarios.At(4).row(j);
      tightened = std::max(tightened, -5 + std::exp(0.1 * (x1 + e[0])) - e[1]);
    }
    EXPECT_NEAR(std::stod(small_bands[i][2]), tightened, 1e-12);
    EXPECT_GT(std::stod(small_bands[i][3]), tightened);
  }

  const auto summary = ReadCsv(dir / "figure2_summary.csv");
  ASSERT_EQ(summary.size(), 1u + 2 + 2 + 2 + 2);
  EXPECT_EQ(summary[0][0], "figure");
  EXPECT_EQ(summary[5][0], "2c");
  EXPECT_EQ(summary[5][4], "5");
  EXPECT_EQ(summary[5][5], "0.2");
  EXPECT_EQ(summary[7][0], "2d");
  EXPECT_DOUBLE_EQ(std::stod(summary[7][6]), kernel_result.satisfaction);

  if (gnuplot) {
    EXPECT_FALSE(fs::exists(dir / "trajectories.png"));  // renamed to figure2d_kernel.png
    for (const char* name : {"figure2a_linear.png", "figure2b_svm.png", "figure2c_small_samples.png",
                             "figure2d_kernel.png", "satisfaction_grid.png"}) {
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
  options.small_sample_count = 2;
  options.gnuplot = "drc-no-such-gnuplot";
  std::ostringstream output, error;
  EXPECT_EQ(WriteFigures(options, output, error), kExitFailure);
  EXPECT_NE(error.str().find("drc-no-such-gnuplot not found"), std::string::npos) << error.str();
  EXPECT_EQ(ReadCsv(dir / "trajectories.csv").size(), 1u + 5);
  EXPECT_EQ(ReadCsv(dir / "satisfaction_grid.csv").size(), 1u);
  for (const char* name : {"figure2a_linear.csv", "figure2a_tightening.csv", "figure2b_svm.csv",
                           "figure2b_svm_grid.csv", "figure2b_svm_dataset.csv", "figure2c_small_samples.csv",
                           "figure2c_tightening.csv", "figure2_summary.csv", "figures.gp"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
    EXPECT_NE(output.str().find((dir / name).string()), std::string::npos) << name;
  }
  for (const char* name : {"figure2a_linear.png", "figure2b_svm.png", "figure2c_small_samples.png",
                           "figure2d_kernel.png", "satisfaction_grid.png"}) {
    EXPECT_FALSE(fs::exists(dir / name)) << name;
  }
  fs::remove_all(dir);
}

TEST(FiguresCommand, BadOptionsExitTwoBeforeRunningAnything) {
  const fs::path dir = fs::path(testing::TempDir()) / ("drc_figures_bad_" + std::to_string(getpid()));
  const std::vector<void (*)(FiguresOptions*)> spoilers = {
      [](FiguresOptions* o) { o->svm_grid_points = 1; },
      [](FiguresOptions* o) { o->small_sample_alpha = 1; },
      [](FiguresOptions* o) { o->small_sample_count = 0; },
      [](FiguresOptions* o) { o->linear_epsilon = 0; },
      [](FiguresOptions* o) { o->svm_training.gamma = -1; },
      [](FiguresOptions* o) { o->svm_dataset.count = 1; },
  };
  for (auto spoil : spoilers) {
    FiguresOptions options = SmallOptions(dir);
    spoil(&options);
    std::ostringstream output, error;
    EXPECT_EQ(WriteFigures(options, output, error), kExitBadInput) << error.str();
    EXPECT_EQ(output.str(), "");
  }
  EXPECT_FALSE(fs::exists(dir));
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
