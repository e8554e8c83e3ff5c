// Tests of DrcService's refusals on the request model (no JSON): each bad
// request fails with its status code at the field that is wrong.
#include "operations/drc_service.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "operations/drc_service_test_support.h"

namespace drc::operations {
namespace {

using ::testing::HasSubstr;

// ---- errors ----------------------------------------------------------------------------

TEST(DrcServiceErrors, DimensionMismatches) {
  DrcService service;
  // Point of 3 entries against a = [1, 2].
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 2, 3}})).status(),
              StatusCode::kInvalidArgument, "/constraint/a");
  // Scenarios of 3 columns against g of 2 entries.
  ExpectError(service.Tighten(Tighten(kLinear, {{1, 2, 3}}, Method("scenario"), {{1, 2}})).status(),
              StatusCode::kInvalidArgument, "/constraint/g");
  // Ragged points: point 1 differs from point 0.
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 2}, {1}})).status(),
              StatusCode::kInvalidArgument, "/points/1");
  // svm over 2 inputs, points of 3.
  api::SvmSpec svm;
  svm.support_vectors = {{0, 0}, {1, 1}};
  svm.coefficients = {1, -1};
  ExpectError(service.Tighten(Tighten(svm, {{0, 0}}, Method("scenario"), {{1, 2, 3}})).status(),
              StatusCode::kInvalidArgument, "/constraint/support_vectors");
  // svm over 2 inputs, scenarios of 3.
  ExpectError(service.Tighten(Tighten(svm, {{0, 0, 0}}, Method("scenario"), {{1, 2}})).status(),
              StatusCode::kInvalidArgument, "/constraint/support_vectors");
  // mlp over 2 inputs, points of 3.
  api::MlpSpec mlp;
  mlp.layers = {api::LayerSpec{{{1, -1}}, {0}, "tanh"}};
  ExpectError(service.Tighten(Tighten(mlp, {{0, 0}}, Method("scenario"), {{1, 2, 3}})).status(),
              StatusCode::kInvalidArgument, "/constraint/layers/0/weights");
  // Solve: a constraint over variable 0 whose a has 2 entries.
  api::ProgramConstraintSpec wide = RobustX1(api::LinearSpec{{1, 1}, {1}, 1}, Method("scenario"));
  ExpectError(service.Solve(Solve2(ExprObjective(), {wide})).status(), StatusCode::kInvalidArgument,
              "/constraints/0/constraint/a");
}

TEST(DrcServiceErrors, ScenarioColumnsTheExpressionDoesNotUse) {
  // xi3 of these scenarios would be ignored silently.
  DrcService service;
  const api::Matrix three_columns = {{0.1, 0.2, 0.3}, {0.4, 0.5, 0.6}};
  Status status =
      service.Tighten(Tighten(api::ExpressionSpec{"x1 + xi1 + xi2"}, three_columns, Method("scenario"), {{1}}))
          .status();
  ExpectError(status, StatusCode::kInvalidArgument, "/scenarios/0");
  EXPECT_EQ(status.message(), "has 3 entries but the expression uses only xi1..xi2: each scenario must have 2 entries");
  api::ProgramConstraintSpec robust = RobustX1(api::ExpressionSpec{"x1 + xi1 - 1"}, Method("scenario"));
  robust.scenarios = {{0.1, 5}, {0.3, 5}};
  ExpectError(service.Solve(Solve2(ExprObjective(), {robust})).status(), StatusCode::kInvalidArgument,
              "/constraints/0/scenarios/0");
  // Exactly as many columns as the expression uses is fine, with x1 + xi1 + xi2
  // = 1 + max(0.3, 0.9) at x1 = 1.
  StatusOr<api::TightenResponse> fitting = service.Tighten(
      Tighten(api::ExpressionSpec{"x1 + xi1 + xi2"}, {{0.1, 0.2}, {0.4, 0.5}}, Method("scenario"), {{1}}));
  ASSERT_TRUE(fitting.ok()) << fitting.status().ToString();
  EXPECT_NEAR(fitting->points[0].scenario_value, 1.9, kTight);
}

TEST(DrcServiceErrors, ParametersWithoutAFiniteAnswerNameTheirField) {
  DrcService service;
  // A margin of 1e100 puts grid points where exp(0.1 z)
  // overflows.
  api::MethodSpec kernel = Method("kernel", 0.1);
  kernel.grid.points_per_dim = 5;
  kernel.grid.margin = 1e100;
  ExpectError(service
                  .Tighten(Tighten(api::ExpressionSpec{"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"}, kScenarios2, kernel,
                                   {{10, 2}}))
                  .status(),
              StatusCode::kInvalidArgument, "/method/grid/margin");
  // g.xi - b overflows for a scenario, so no finite b_tightened.
  ExpectError(
      service.Tighten(Tighten(api::LinearSpec{{1, 1}, {1e150, 1}, 0}, {{1e300, 0}}, Method("scenario"), {})).status(),
      StatusCode::kInvalidArgument, "/scenarios");
}
TEST(DrcServiceErrors, MlpDimensionMatchesAndEvaluates) {
  // Sanity for the mismatch above: the same mlp with consistent sizes works,
  // C = tanh(s1 - s2), s = x + xi.
  DrcService service;
  api::MlpSpec mlp;
  mlp.layers = {api::LayerSpec{{{1, -1}}, {0.1}, "tanh"}};
  StatusOr<api::TightenResponse> response =
      service.Tighten(Tighten(mlp, {{0, 0}, {0.5, -0.5}}, Method("scenario"), {{0.2, 0.1}}));
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_NEAR(response->points[0].scenario_value, std::tanh(0.7 - (-0.4) + 0.1), 1e-12);
  EXPECT_EQ(response->points[0].argmax_scenario, 1);
}

TEST(DrcServiceErrors, BadExpressionNamesPosition) {
  DrcService service;
  Status status =
      service.Tighten(Tighten(api::ExpressionSpec{"x1 + * xi1"}, {{0.0}}, Method("scenario"), {{1}})).status();
  ExpectError(status, StatusCode::kInvalidArgument, "/constraint/expr");
  EXPECT_THAT(status.message(), HasSubstr("position"));
  // An objective expression naming an uncertainty.
  api::ObjectiveSpec objective;
  objective.expr = "x1 + xi1";
  status = service.Solve(Solve2(objective, {})).status();
  ExpectError(status, StatusCode::kInvalidArgument, "/objective/expr");
  // A solve constraint expression.
  api::ProgramConstraintSpec bad;
  bad.constraint = api::ExpressionSpec{"x1 +"};
  status = service.Solve(Solve2(ExprObjective(), {bad})).status();
  ExpectError(status, StatusCode::kInvalidArgument, "/constraints/0/constraint/expr");
  EXPECT_THAT(status.message(), HasSubstr("position"));
}

TEST(DrcServiceErrors, UnknownVariableIndexInSolve) {
  DrcService service;
  api::ProgramConstraintSpec spec = RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("scenario"));
  spec.variables = {5};
  ExpectError(service.Solve(Solve2(ExprObjective(), {spec})).status(), StatusCode::kInvalidArgument,
              "/constraints/0/variables/0");
}

TEST(DrcServiceErrors, KernelWithZeroEpsilon) {
  DrcService service;
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("kernel", 0), {{1, 1}})).status(),
              StatusCode::kInvalidArgument, "/method/epsilon");
  ExpectError(
      service.Solve(Solve2(ExprObjective(), {RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("kernel", 0))})).status(),
      StatusCode::kInvalidArgument, "/constraints/0/method/epsilon");
}

TEST(DrcServiceErrors, KernelMedianHeuristicOnIdenticalScenarios) {
  // All pairwise distances are 0: no bandwidth can be chosen.
  DrcService service;
  ExpectError(service.Tighten(Tighten(api::ExpressionSpec{"x1 + xi1"}, {{0.5}, {0.5}, {0.5}}, Method("kernel", 0.1),
                                      {{0}})).status(),
              StatusCode::kInvalidArgument, "/method/bandwidth");
}

TEST(DrcServiceErrors, UnknownMethodName) {
  DrcService service;
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("wasserstein", 0.1), {})).status(),
              StatusCode::kInvalidArgument, "/method/name");
}

TEST(DrcServiceErrors, LimitsExceeded) {
  ServiceLimits limits;
  limits.max_scenarios = 2;
  limits.max_points = 1;
  limits.max_constraints = 1;
  limits.max_variables = 1;
  DrcService service(limits);
  ExpectError(service.Tighten(Tighten(kLinear, kLinearScenarios, Method("scenario"), {{1, 1}})).status(),
              StatusCode::kResourceExhausted, "/scenarios");
  ExpectError(service.Tighten(Tighten(kLinear, {{0, 0}}, Method("scenario"), {{1, 1}, {2, 2}})).status(),
              StatusCode::kResourceExhausted, "/points");
  api::ProgramConstraintSpec three = RobustX1(api::LinearSpec{{1}, {1}, 1}, Method("scenario"));
  three.scenarios = {{0.1}, {0.2}, {0.3}};
  api::SolveRequest request = Solve2(ExprObjective(), {three});
  request.variables.dimension = 1;
  request.objective.expr = "(x1 - 2)^2";
  ExpectError(service.Solve(request).status(), StatusCode::kResourceExhausted, "/constraints/0/scenarios");
  request.constraints.push_back(three);
  ExpectError(service.Solve(request).status(), StatusCode::kResourceExhausted, "/constraints");
  ExpectError(service.Solve(Solve2(ExprObjective(), {})).status(), StatusCode::kResourceExhausted,
              "/variables/dimension");
  ExpectError(service.Mmd({kMmdX, kMmdY, 1.0}).status(), StatusCode::kResourceExhausted, "/x");
  // Within the limits the same service works.
  StatusOr<api::TightenResponse> ok = service.Tighten(Tighten(kLinear, {{0, 0}}, Method("scenario"), {{1, 1}}));
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_NEAR(ok->points[0].robust_value, 0.0, kTight);  // 1 + 2 + 0 - 3
}


}  // namespace
}  // namespace drc::operations
