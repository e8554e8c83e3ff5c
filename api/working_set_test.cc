#include "api/working_set.h"

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/controller_codec.h"
#include "api/example_requests.h"
#include "api/json_codec.h"

namespace drc::api {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

json Identity(int size, double diagonal) {
  json rows = json::array();
  for (int i = 0; i < size; ++i) {
    json row = json::array();
    for (int j = 0; j < size; ++j) row.push_back(i == j ? diagonal : 0.0);
    rows.push_back(row);
  }
  return rows;
}

// The issue's first reproduction: 64 states, one input, horizon 200, 1000
// scenarios, one linear state constraint with the gradient method.
json LargeController() {
  json input = json::array();
  for (int i = 0; i < 64; ++i) input.push_back(json::array({i == 63 ? 1.0 : 0.0}));
  json a = json::array();
  for (int i = 0; i < 64; ++i) a.push_back(i == 0 ? 1.0 : 0.0);
  return json{{"system", {{"A", Identity(64, 0.9)}, {"B", input}}},
              {"cost", {{"Q", Identity(64, 1)}, {"R", json::array({json::array({1.0})})}}},
              {"horizon", 200},
              {"constraints", json::array({{{"constraint", {{"type", "linear"}, {"a", a}, {"b", 3}}},
                                            {"method", {{"name", "gradient"}, {"epsilon", 0.1}}}}})},
              {"noise", {{"covariance", Identity(64, 0.01)}}},
              {"scenarios", {{"count", 1000}}},
              {"initial_state", json(std::vector<double>(64, 1.0))}};
}

TEST(WorkingSet, EveryExampleIsAccepted) {
  for (const char* name : {"tighten-kernel.json", "tighten-linear.json"}) {
    StatusOr<TightenRequest> request = DecodeTightenRequest(testing::ExampleRequest(name));
    EXPECT_TRUE(request.ok()) << name << ": " << request.status().ToString();
  }
  StatusOr<SolveRequest> solve = DecodeSolveRequest(testing::ExampleRequest("solve.json"));
  EXPECT_TRUE(solve.ok()) << solve.status().ToString();
  for (const char* name : {"controller-pbox.json", "controller-pexp.json"}) {
    StatusOr<ControllerCreateRequest> request = DecodeControllerCreateRequest(testing::ExampleRequest(name));
    ASSERT_TRUE(request.ok()) << name << ": " << request.status().ToString();
    // Far below the limit: these are interactive requests.
    EXPECT_LT(EstimateControllerWorkingSet(request->controller, 35).bytes, 50e6) << name;
  }
  StatusOr<ExperimentCreateRequest> experiment = DecodeExperimentCreateRequest(testing::ExampleRequest("experiment-small.json"));
  EXPECT_TRUE(experiment.ok()) << experiment.status().ToString();
}

TEST(WorkingSet, CountsFollowTheTubeProgram) {
  // controller-pexp: n = 2, m = 1, horizon 10, one expression constraint with
  // the gradient method; with N = 35 scenarios every stage has N value rows
  // and N gradient-norm rows over z_i (2 variables) and the stage's slack.
  StatusOr<ControllerCreateRequest> request = DecodeControllerCreateRequest(testing::ExampleRequest("controller-pexp.json"));
  ASSERT_TRUE(request.ok()) << request.status().ToString();
  WorkingSetEstimate estimate = EstimateControllerWorkingSet(request->controller, 35);
  EXPECT_EQ(estimate.variables, 10 * (2 + 1));
  EXPECT_EQ(estimate.constraints, 10 * 2 + 10 * 2 * 35);                   // dynamics + stages
  EXPECT_EQ(estimate.jacobian_nonzeros, 10 * 2 * (1 + 1 + 2) + 10 * 2 * 35 * 3);
  EXPECT_EQ(estimate.hessian_nonzeros, 10 * 2 * 35 * 3);                  // 2 x 2 triangles
  EXPECT_EQ(estimate.dominating_field, "/scenarios/level");
}

TEST(WorkingSet, LargeControllerIsRefusedAtTheHorizon) {
  // The dense (T (n + m))^2 objective Hessian alone: 24 * 13000^2 = 4.1 GB.
  Status status = DecodeControllerCreateRequest(LargeController()).status();
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(status.field(), "/horizon");
  EXPECT_THAT(status.message(), HasSubstr("over the limit of 1074 MB"));
  // A tenth of the horizon fits.
  json shorter = LargeController();
  shorter["horizon"] = 20;
  EXPECT_TRUE(DecodeControllerCreateRequest(shorter).ok());
}

TEST(WorkingSet, ManyScenariosAreRefusedAtTheCount) {
  // The issue's second reproduction: 62000 trajectories of e(0..400) with
  // n = 2 are 49.6 million stored values, 5.5 GB at 110 bytes each.
  json document = testing::ExampleRequest("controller-pbox.json");
  document["horizon"] = 200;
  document["scenarios"] = {{"count", 62000}};
  Status status = DecodeControllerCreateRequest(document).status();
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(status.field(), "/scenarios/count");
  document["scenarios"] = {{"count", 5000}};
  EXPECT_TRUE(DecodeControllerCreateRequest(document).ok());
  // An experiment keeps its T + N + 1 time indices in memory only.
  json experiment = testing::ExampleRequest("experiment-small.json");
  experiment["scenarios"] = {{"count", 100000}};
  experiment["steps"] = 99000;
  status = DecodeExperimentCreateRequest(experiment).status();
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(status.field(), "/scenarios/count");
}

TEST(WorkingSet, KernelTightenGrowsWithTheSquareOfTheScenarios) {
  json document = testing::ExampleRequest("tighten-kernel.json");
  json scenarios = json::array();
  for (int i = 0; i < 10000; ++i) scenarios.push_back(json::array({i * 1e-3, -i * 1e-3}));
  document["scenarios"] = scenarios;
  // N = 10000, S = N + 25: the Gram and feature matrices alone are
  // 8 (2 N^2 + 2 S N) = 3.2 GB.
  StatusOr<TightenRequest> request = DecodeTightenRequest(document);
  EXPECT_EQ(request.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(request.status().field(), "/scenarios");
  // The scenario method over the same scenarios only evaluates them.
  document["method"] = {{"name", "scenario"}};
  EXPECT_TRUE(DecodeTightenRequest(document).ok());
}

TEST(WorkingSet, DenseSolveObjectiveIsRefusedAtTheDimension) {
  json document = {{"variables", {{"dimension", 5000}}}, {"objective", {{"expr", "x1^2"}}}};
  Status status = DecodeSolveRequest(document).status();
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(status.field(), "/variables/dimension");
  document["variables"]["dimension"] = 2000;  // measured: 203 MB peak
  EXPECT_TRUE(DecodeSolveRequest(document).ok());
}

}  // namespace
}  // namespace drc::api
