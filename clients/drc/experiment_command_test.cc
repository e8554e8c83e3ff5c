#include "clients/drc/experiment_command.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clients/drc/drc_command.h"
#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::cli {
namespace {

TEST(ExperimentCommand, TableOneJsonMatchesTheLibrary) {
  std::ostringstream output, error;
  const int code = RunExperimentCommand({"table1", "--json", "--runs", "2", "--steps", "3", "--lambda", "0.1",
                                         "--seed", "9", "--gradient-epsilon", "0.3"},
                                        output, error);
  ASSERT_EQ(code, kExitOk) << error.str();
  const nlohmann::json table = nlohmann::json::parse(output.str());
  ASSERT_EQ(table["rows"].size(), 3u);
  EXPECT_EQ(table["rows"][1]["method"], "gradient");
  EXPECT_DOUBLE_EQ(table["rows"][1]["epsilon"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(table["rows"][1]["paper"].get<double>(), 0.994);
  // The same experiment through the library gives the same rate.
  PaperExperiment experiment;
  experiment.method = RobustMethodKind::kGradient;
  experiment.epsilon = 0.3;
  experiment.lambda = 0.1;
  experiment.runs = 2;
  experiment.steps = 3;
  experiment.seed = 9;
  auto result = EvaluateClosedLoop(*BuildPaperClosedLoop(experiment));
  ASSERT_TRUE(result.ok());
  EXPECT_DOUBLE_EQ(table["rows"][1]["satisfaction"].get<double>(), result->satisfaction);
  EXPECT_DOUBLE_EQ(table["rows"][1]["mean_cost"].get<double>(), result->mean_cost);
  // --json is quiet: no progress lines.
  EXPECT_EQ(error.str(), "");
}

// --adaptation gives one row per mode, each the library's closed loop with
// that adaptation; bad adaptation flags name themselves.
TEST(ExperimentCommand, AdaptationRowsMatchTheLibrary) {
  std::ostringstream output, error;
  const int code = RunExperimentCommand({"table1", "--json", "--runs", "2", "--steps", "4", "--lambda", "0.1",
                                         "--method", "scenario", "--adaptation", "off", "--adaptation", "auto",
                                         "--refresh-min-window", "3"},
                                        output, error);
  ASSERT_EQ(code, kExitOk) << error.str();
  const nlohmann::json table = nlohmann::json::parse(output.str());
  ASSERT_EQ(table["rows"].size(), 2u);
  EXPECT_EQ(table["rows"][0]["adaptation"], "off");
  EXPECT_FALSE(table["rows"][0].contains("refreshed_by_step"));
  EXPECT_EQ(table["rows"][1]["adaptation"], "auto");
  EXPECT_FALSE(table["rows"][1].contains("paper")) << "the paper's rates are of offline controllers";
  // Step 0 has no residual yet; every later step draws from the residuals.
  EXPECT_EQ(table["rows"][1]["refreshed_by_step"], nlohmann::json::array({0, 1, 1, 1}));
  PaperExperiment experiment;
  experiment.method = RobustMethodKind::kScenario;
  experiment.lambda = 0.1;
  experiment.runs = 2;
  experiment.steps = 4;
  experiment.adaptation.mode = AdaptationMode::kAuto;
  experiment.adaptation.refresh.min_window = 3;
  auto result = EvaluateClosedLoop(*BuildPaperClosedLoop(experiment));
  ASSERT_TRUE(result.ok());
  EXPECT_DOUBLE_EQ(table["rows"][1]["satisfaction"].get<double>(), result->satisfaction);
  EXPECT_DOUBLE_EQ(table["rows"][1]["mean_cost"].get<double>(), result->mean_cost);

  for (const std::vector<std::string>& flags :
       {std::vector<std::string>{"--adaptation", "sometimes"}, {"--radius-concentration", "hoeffding"},
        {"--radius-floor", "2"}, {"--adaptation-window", "0"}}) {
    std::ostringstream bad_output, bad_error;
    std::vector<std::string> arguments = {"table1", "--runs", "1", "--steps", "1"};
    arguments.insert(arguments.end(), flags.begin(), flags.end());
    EXPECT_EQ(RunExperimentCommand(arguments, bad_output, bad_error), kExitBadInput) << flags[0];
    EXPECT_NE(bad_error.str().find(flags[0] == "--radius-floor" ? "radius.ceiling" : flags[0]), std::string::npos)
        << bad_error.str();
  }
}

// --solver reaches every step's solve: the rows are those of the library's
// experiment with the same backend.
TEST(ExperimentCommand, SolverFlagChoosesTheBackend) {
  std::ostringstream output, error;
  const int code = RunExperimentCommand({"table1", "--json", "--runs", "1", "--steps", "3", "--lambda", "0.1",
                                         "--method", "scenario", "--solver", "ipopt"},
                                        output, error);
  ASSERT_EQ(code, kExitOk) << error.str();
  const nlohmann::json table = nlohmann::json::parse(output.str());
  ASSERT_EQ(table["rows"].size(), 1u);
  PaperExperiment experiment;
  experiment.method = RobustMethodKind::kScenario;
  experiment.lambda = 0.1;
  experiment.runs = 1;
  experiment.steps = 3;
  experiment.solver = SolverChoice::kIpopt;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  ASSERT_TRUE(spec.ok());
  EXPECT_EQ(spec->controller.options.solver, SolverChoice::kIpopt);
  auto result = EvaluateClosedLoop(*spec);
  ASSERT_TRUE(result.ok());
  EXPECT_DOUBLE_EQ(table["rows"][0]["satisfaction"].get<double>(), result->satisfaction);
  EXPECT_DOUBLE_EQ(table["rows"][0]["mean_cost"].get<double>(), result->mean_cost);
}

// Without --json (and stderr not a terminal) a line at each tenth of the
// table's runs, naming the row and the whole table's count, and a text
// table; a method swept over several radii gets the paper's rate once,
// under the table, not beside each radius.
TEST(ExperimentCommand, TextTableReportsProgressAndThePaperRateOnce) {
  std::ostringstream output, error;
  ASSERT_EQ(RunExperimentCommand({"table1", "--runs", "2", "--steps", "2", "--lambda", "0.1", "--method", "scenario",
                                  "--method", "gradient", "--gradient-epsilon", "0.1", "--gradient-epsilon", "0.3"},
                                 output, error),
            kExitOk)
      << error.str();
  const std::string progress = error.str();
  EXPECT_NE(progress.find("experiment: scenario lambda 0.1 eps 0 N 34, run 1/2; 1/6 runs, "), std::string::npos)
      << progress;
  EXPECT_NE(progress.find("experiment: gradient lambda 0.1 eps 0.3 N 34, run 2/2; 6/6 runs, "), std::string::npos)
      << progress;
  EXPECT_NE(progress.find(" elapsed, done\n"), std::string::npos) << progress;
  // Six runs, ten tenths: one line per run.
  EXPECT_EQ(std::count(progress.begin(), progress.end(), '\n'), 6) << progress;
  const std::string text = output.str();
  std::istringstream lines(text);
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(lines, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 6u) << text;  // title, column names, 3 rows, 1 paper rate
  EXPECT_EQ(rows[2].rfind("scenario ", 0), 0u) << rows[2];
  EXPECT_NE(rows[2].find("  0.812 "), std::string::npos) << rows[2];
  EXPECT_EQ(rows[3].rfind("gradient ", 0), 0u) << rows[3];
  EXPECT_EQ(rows[3].find("0.994"), std::string::npos) << rows[3];
  EXPECT_EQ(rows[4].find("0.994"), std::string::npos) << rows[4];
  EXPECT_EQ(rows[5], "paper, gradient at lambda 0.1 (its epsilon not given): 0.994");
}

TEST(ExperimentCommand, MethodFilterRunsOnlyTheNamedMethods) {
  std::ostringstream output, error;
  ASSERT_EQ(RunExperimentCommand({"table1", "--json", "--runs", "1", "--steps", "2", "--lambda", "0.1", "--method",
                                  "gradient", "--method", "scenario"},
                                 output, error),
            kExitOk)
      << error.str();
  const nlohmann::json table = nlohmann::json::parse(output.str());
  ASSERT_EQ(table["rows"].size(), 2u);
  EXPECT_EQ(table["rows"][0]["method"], "gradient");
  EXPECT_EQ(table["rows"][1]["method"], "scenario");
}

TEST(ExperimentCommand, RepeatedRadiiSweepEachMethod) {
  std::ostringstream output, error;
  ASSERT_EQ(RunExperimentCommand({"table1", "--json", "--runs", "1", "--steps", "2", "--lambda", "0.1", "--method",
                                  "gradient", "--gradient-epsilon", "0.2", "--gradient-epsilon", "0.4"},
                                 output, error),
            kExitOk)
      << error.str();
  const nlohmann::json table = nlohmann::json::parse(output.str());
  ASSERT_EQ(table["rows"].size(), 2u);
  EXPECT_DOUBLE_EQ(table["rows"][0]["epsilon"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(table["rows"][1]["epsilon"].get<double>(), 0.4);
}

TEST(ExperimentCommand, SmallSamplesUseTheLemmaOneRadius) {
  std::ostringstream output, error;
  ASSERT_EQ(RunExperimentCommand({"small-samples", "--json", "--runs", "2", "--steps", "3", "--count", "5",
                                  "--count", "10", "--seed", "4"},
                                 output, error),
            kExitOk)
      << error.str();
  const nlohmann::json table = nlohmann::json::parse(output.str());
  ASSERT_EQ(table["rows"].size(), 4u);
  // Rows: N = 5 scenario, N = 5 kernel, N = 10 scenario, N = 10 kernel; no shift.
  EXPECT_EQ(table["rows"][1]["method"], "kernel");
  EXPECT_EQ(table["rows"][1]["scenario_count"], 5);
  EXPECT_DOUBLE_EQ(table["rows"][1]["lambda"].get<double>(), 0);
  EXPECT_NEAR(table["rows"][1]["epsilon"].get<double>(), std::sqrt(1.0 / 5) + std::sqrt(2 * std::log(1 / 0.15) / 5),
              1e-12);
  EXPECT_NEAR(table["rows"][3]["epsilon"].get<double>(), std::sqrt(0.1) + std::sqrt(2 * std::log(1 / 0.15) / 10),
              1e-12);
  EXPECT_DOUBLE_EQ(table["rows"][0]["epsilon"].get<double>(), 0);
  EXPECT_FALSE(table["rows"][0].contains("paper"));
  PaperExperiment experiment;
  experiment.method = RobustMethodKind::kKernel;
  experiment.epsilon = table["rows"][3]["epsilon"].get<double>();
  experiment.lambda = 0;
  experiment.noise_variance = 0.2;
  experiment.scenario_count = 10;
  experiment.max_iterations = 300;
  experiment.runs = 2;
  experiment.steps = 3;
  experiment.seed = 4;
  auto result = EvaluateClosedLoop(*BuildPaperClosedLoop(experiment));
  ASSERT_TRUE(result.ok());
  EXPECT_DOUBLE_EQ(table["rows"][3]["satisfaction"].get<double>(), result->satisfaction);
  EXPECT_DOUBLE_EQ(table["rows"][3]["mean_cost"].get<double>(), result->mean_cost);
}

TEST(ExperimentCommand, BadArgumentsExitTwo) {
  for (const std::vector<std::string>& arguments :
       std::vector<std::vector<std::string>>{{"table2"}, {"table1", "--runs"}, {"table1", "--runs", "0"},
                                             {"table1", "--lambda", "x"}, {"table1", "--bogus", "1"},
                                             {"table1", "--method", "rkhs_norm"}, {"table1", "--count", "5"},
                                             {"small-samples", "--method", "gradient"},
                                             {"small-samples", "--count", "0"}, {"small-samples", "--alpha", "1"},
                                             {"small-samples", "--kernel-epsilon", "0.1"},
                                             {"table1", "--solver", "osqp"}, {"small-samples", "--solver", "SQP"}}) {
    std::ostringstream output, error;
    EXPECT_EQ(RunExperimentCommand(arguments, output, error), kExitBadInput) << arguments.back();
    EXPECT_EQ(output.str(), "");
    EXPECT_EQ(error.str().rfind("drc: ", 0), 0u);
  }
}

}  // namespace
}  // namespace drc::cli
