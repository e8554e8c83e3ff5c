#include "clients/drc/experiment_command.h"

#include <sstream>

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
  EXPECT_NE(error.str().find("table1: kernel lambda 0.1: 2/2 runs"), std::string::npos);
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

TEST(ExperimentCommand, BadArgumentsExitTwo) {
  for (const std::vector<std::string>& arguments :
       std::vector<std::vector<std::string>>{{"table2"}, {"table1", "--runs"}, {"table1", "--runs", "0"},
                                             {"table1", "--lambda", "x"}, {"table1", "--bogus", "1"},
                                             {"table1", "--method", "rkhs_norm"}}) {
    std::ostringstream output, error;
    EXPECT_EQ(RunExperimentCommand(arguments, output, error), kExitBadInput) << arguments.back();
    EXPECT_EQ(output.str(), "");
    EXPECT_EQ(error.str().rfind("drc: ", 0), 0u);
  }
}

}  // namespace
}  // namespace drc::cli
