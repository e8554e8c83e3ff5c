#include "api/controller_checks.h"

#include <string>

#include <gtest/gtest.h>

#include "api/controller_codec.h"
#include "api/example_requests.h"
#include "api/json_codec.h"

namespace drc::api {
namespace {

using nlohmann::json;

// An example, one edit (replace the value at a JSON pointer), and the field
// the decoder must refuse it at.
struct CrossFieldCase {
  const char* example;
  const char* edit_at;
  const char* edit_value;
  const char* field;
};

Status DecodeEdited(const CrossFieldCase& input) {
  json document = testing::ExampleRequest(input.example);
  document[json::json_pointer(input.edit_at)] = json::parse(input.edit_value);
  if (std::string(input.example).rfind("experiment", 0) == 0) {
    return DecodeExperimentCreateRequest(document).status();
  }
  return DecodeControllerCreateRequest(document).status();
}

// Every example's n = 2 (A 2 x 2), m = 1 (B 2 x 1).
const CrossFieldCase kCases[] = {
    // The noise is checked even when error_samples replace it.
    {"controller-pexp.json", "/scenarios", R"({"error_samples": [[0.1, 0], [0, 0.1]]})", ""},
    {"controller-pexp.json", "/noise/covariance", "[[0.1, 0], [0, -0.1]]", "/noise/covariance"},
    {"controller-pexp.json", "/noise/covariance", "[[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]", "/noise/covariance"},
    {"controller-pexp.json", "/noise", R"({"samples": [[0.1, 0.2, 0.3]]})", "/noise/samples/0"},
    // An experiment's plant is checked at submission.
    {"experiment-small.json", "/plant/B", "[[1, 2, 3]]", "/plant/B"},
    {"experiment-small.json", "/plant/B", "[[1, 2], [3, 4]]", "/plant/B/0"},
    {"experiment-small.json", "/plant/mismatch_pattern", "[[1]]", "/plant/mismatch_pattern"},
    {"experiment-small.json", "/plant/noise", R"({"covariance": [[-1, 0], [0, 1]]})", "/plant/noise/covariance"},
    {"experiment-small.json", "/cost/Q", "[[1, 0], [0, -1]]", "/cost/Q"},
    {"experiment-small.json", "/constraints/0/constraint/expr", R"("x3 + xi1")", "/constraints/0/constraint/expr"},
    // The error names the field that is wrong, not a consequence of it.
    {"controller-pexp.json", "/system/B", "[[0.5], [1]]", ""},
    {"controller-pexp.json", "/cost/R", "[[1, 0], [0, 1]]", "/system/B/0"},
    {"controller-pexp.json", "/cost/R", "[[0]]", "/cost/R"},
    {"controller-pexp.json", "/cost/Q", "[[1]]", "/cost/Q"},
    {"controller-pexp.json", "/initial_state", "[1, 2, 3]", "/initial_state"},
    {"controller-pexp.json", "/input_bounds", R"({"lower": [-1, -1]})", "/input_bounds/lower"},
    {"controller-pexp.json", "/scenarios", R"({"error_samples": [[0.1, 0, 0]]})", "/scenarios/error_samples/0"},
    {"controller-pbox.json", "/constraints/1/constraint/a", "[0, 1, 0]", "/constraints/1/constraint/a"},
    {"controller-pbox.json", "/constraints/0/constraint/g", "[1]", "/constraints/0/constraint/g"},
    {"controller-pbox.json", "/constraints/0/method",
     R"({"name": "kernel", "epsilon": 0.1, "grid": {"points_per_dim": 64}})", ""},
};

TEST(ControllerChecks, ExamplesAreAccepted) {
  for (const char* name : {"controller-pbox.json", "controller-pexp.json"}) {
    StatusOr<ControllerCreateRequest> decoded = DecodeControllerCreateRequest(testing::ExampleRequest(name));
    EXPECT_TRUE(decoded.ok()) << name << ": " << decoded.status().ToString();
  }
  StatusOr<ExperimentCreateRequest> experiment = DecodeExperimentCreateRequest(testing::ExampleRequest("experiment-small.json"));
  EXPECT_TRUE(experiment.ok()) << experiment.status().ToString();
}

TEST(ControllerChecks, EachMismatchIsReportedAtTheWrongField) {
  for (const CrossFieldCase& input : kCases) {
    SCOPED_TRACE(std::string(input.example) + " " + input.edit_at + " = " + input.edit_value);
    Status status = DecodeEdited(input);
    if (std::string(input.field).empty()) {
      EXPECT_TRUE(status.ok()) << status.ToString();
      continue;
    }
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << status.ToString();
    EXPECT_EQ(status.field(), input.field) << status.ToString();
  }
}

TEST(ControllerChecks, MessagesNameBothSides) {
  Status narrow_b = DecodeEdited({"controller-pexp.json", "/cost/R", "[[1, 0], [0, 1]]", ""});
  EXPECT_EQ(narrow_b.message(), "has 1 entries but R is 2 x 2 (one column per input)");
  Status plant = DecodeEdited({"experiment-small.json", "/plant/B", "[[1, 2, 3]]", ""});
  EXPECT_EQ(plant.message(), "has 1 rows but the system has 2 states");
  Status indefinite = DecodeEdited({"controller-pexp.json", "/noise/covariance", "[[0.1, 0], [0, -0.1]]", ""});
  EXPECT_EQ(indefinite.message(), "the covariance must be positive semidefinite; its smallest eigenvalue is -0.1");
}

TEST(ControllerChecks, ScenarioCountForEachForm) {
  EXPECT_EQ(*ScenarioCountFor(ScenarioCountSpec{7}, 2), 7);
  EXPECT_EQ(*ScenarioCountFor(ScenarioSamplesSpec{{{0, 0}, {1, 1}, {2, 2}}}, 2), 3);
  // The paper's double integrator: p = 0.85, beta = 0.15 and d = n = 2 give
  // the simplified bound 34.54 (solvers/mpc/scenario_count_choice.h), so 35.
  StatusOr<int> level = ScenarioCountFor(ScenarioLevelSpec{}, 2);
  ASSERT_TRUE(level.ok()) << level.status().ToString();
  EXPECT_EQ(*level, 35);
}

}  // namespace
}  // namespace drc::api
