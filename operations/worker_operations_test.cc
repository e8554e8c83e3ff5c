#include "operations/worker_operations.h"

#include <string>

#include <gtest/gtest.h>

#include "api/controller_codec.h"
#include "api/json_codec.h"

namespace drc::operations {
namespace {

using nlohmann::json;

json Parse(const std::string& text) {
  StatusOr<json> parsed = drc::ParseJson(text);
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
  return parsed.ok() ? *parsed : json();
}

constexpr const char* kCreateBody = R"({
  "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
  "cost": {"Q": [[1, 0], [0, 1]], "R": [[1]]},
  "horizon": 10,
  "constraints": [{"constraint": {"type": "expression", "expr": "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"},
                   "method": {"name": "gradient", "epsilon": 0.1}}],
  "input_bounds": {"lower": [-10], "upper": [10]},
  "noise": {"covariance": [[0.1, 0], [0, 0.1]]},
  "scenarios": {"level": 0.85, "beta": 0.15},
  "initial_state": [10, 0],
  "seed": 1})";

TEST(RunWorkerOperation, StatelessOperationsAnswerAsOverHttp) {
  WorkerState worker;
  StatusOr<json> reply = RunWorkerOperation(
      worker, Parse(R"({"op": "scenario-count", "request": {"level": 0.85, "beta": 0.15, "dimension": 2}})"));
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ((*reply)["simplified"], 35);
  EXPECT_EQ((*reply)["exact"], 22);
  // Request errors point into the request, not into the job.
  StatusOr<json> bad = RunWorkerOperation(worker, Parse(R"({"op": "scenario-count", "request": {"level": 2,
                                                           "beta": 0.15, "dimension": 2}})"));
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().field(), "/level");
  // A solve gets the deadline as its time limit and still answers.
  StatusOr<json> solve = RunWorkerOperation(worker, Parse(R"({"op": "solve", "deadline_ms": 5000, "request": {
      "variables": {"dimension": 1}, "objective": {"quadratic": {"H": [[2]], "c": [-2]}}}})"));
  ASSERT_TRUE(solve.ok()) << solve.status().ToString();
  EXPECT_EQ((*solve)["status"], "optimal");
  EXPECT_NEAR((*solve)["x"][0].get<double>(), 1, 1e-8);
}

TEST(RunWorkerOperation, MalformedJobsAndLateJobs) {
  WorkerState worker;
  EXPECT_EQ(RunWorkerOperation(worker, Parse(R"({"op": "fly", "request": {}})")).status().code(),
            StatusCode::kInternal);
  EXPECT_EQ(RunWorkerOperation(worker, Parse(R"({"request": {}})")).status().code(), StatusCode::kInternal);
  EXPECT_EQ(RunWorkerOperation(worker, Parse(R"({"op": "mmd"})")).status().code(), StatusCode::kInternal);
  EXPECT_EQ(RunWorkerOperation(worker, Parse(R"({"op": "mmd", "request": {}, "deadline_ms": 0})")).status().code(),
            StatusCode::kDeadlineExceeded);
  EXPECT_EQ(RunWorkerOperation(worker, Parse(R"({"op": "controller.step", "request": {"x": [1, 2]},
                                                "controller_id": "c", "revision": 1})"))
                .status()
                .code(),
            StatusCode::kInternal);  // no state
}

TEST(RunWorkerOperation, CreateThenStepThroughTheProtocol) {
  WorkerState creator;
  StatusOr<json> created =
      RunWorkerOperation(creator, json::object({{"op", "controller.create"}, {"request", Parse(kCreateBody)},
                                                {"controller_id", "c-1"}}));
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  StatusOr<api::ControllerView> view = api::DecodeControllerView((*created)["controller"]);
  ASSERT_TRUE(view.ok()) << view.status().ToString();
  EXPECT_EQ(view->id, "c-1");
  EXPECT_EQ(view->scenario_count, 35);
  EXPECT_EQ((*created)["scenarios"]["rows"], 21);  // e(0..2N)
  EXPECT_EQ((*created)["scenarios"]["cols"], 70);
  EXPECT_EQ((*created)["state"]["step"], 0);

  // A fresh worker does not hold c-1: without the stored parts it asks for them.
  WorkerState worker;
  json step = json::object({{"op", "controller.step"},
                            {"request", {{"x", {10, 0}}}},
                            {"controller_id", "c-1"},
                            {"revision", 1},
                            {"state", (*created)["state"]},
                            {"deadline_ms", 10000}});
  StatusOr<json> miss = RunWorkerOperation(worker, step);
  ASSERT_TRUE(miss.ok()) << miss.status().ToString();
  EXPECT_EQ(*miss, json::object({{"cache_miss", true}}));

  json full = step;
  full["spec_json"] = std::string(kCreateBody);
  full["scenarios"] = (*created)["scenarios"];
  StatusOr<json> first = RunWorkerOperation(worker, Parse(full.dump()));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ((*first)["rebuilt"], true);
  StatusOr<api::StepResponse> response = api::DecodeStepResponse((*first)["response"]);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->status, "optimal");
  EXPECT_EQ(response->predicted_nominal.size(), 11u);

  // The next step (revision 2, the state just returned) is served from the cache.
  step["revision"] = 2;
  step["state"] = (*first)["state"];
  step["request"]["x"] = {9.2, -1.1};
  StatusOr<json> second = RunWorkerOperation(worker, Parse(step.dump()));
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ((*second)["rebuilt"], false);
  EXPECT_EQ((*second)["state"]["step"], 2);

  // Reset through the protocol.
  StatusOr<json> reset = RunWorkerOperation(worker, json::object({{"op", "controller.reset"},
                                                                  {"request", {{"initial_state", {10, 0}}}},
                                                                  {"controller_id", "c-1"},
                                                                  {"revision", 3}}));
  ASSERT_TRUE(reset.ok()) << reset.status().ToString();
  EXPECT_EQ((*reset)["controller"]["step"], 0);
  EXPECT_EQ((*reset)["state"]["has_plan"], false);
  // The user's bad measurement names its field.
  step["revision"] = 4;
  step["state"] = (*reset)["state"];
  step["request"]["x"] = {1, 2, 3};
  EXPECT_EQ(RunWorkerOperation(worker, step).status().field(), "/x");
}

TEST(RunWorkerOperation, ExperimentChunk) {
  json request = Parse(kCreateBody);
  request["constraints"][0]["method"] = {{"name", "scenario"}};
  request["plant"] = {{"mismatch_lambda", 0.1}};
  request["runs"] = 3;
  request["steps"] = 2;
  WorkerState worker;
  StatusOr<json> chunk = RunWorkerOperation(
      worker, json::object({{"op", "experiment.chunk"}, {"request", request}, {"first_run", 1}, {"run_count", 2}}));
  ASSERT_TRUE(chunk.ok()) << chunk.status().ToString();
  EXPECT_EQ((*chunk)["complete"], true);
  ASSERT_EQ((*chunk)["runs"].size(), 2u);
  StatusOr<api::ClosedLoopRunModel> run = api::DecodeClosedLoopRun((*chunk)["runs"][1]);
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  EXPECT_EQ(run->run, 2);
  EXPECT_EQ(run->satisfied.size(), 2u);
  EXPECT_TRUE(run->states.empty());
  // The range is the daemon's responsibility.
  EXPECT_EQ(RunWorkerOperation(worker, json::object({{"op", "experiment.chunk"},
                                                     {"request", request},
                                                     {"first_run", 2},
                                                     {"run_count", 2}}))
                .status()
                .code(),
            StatusCode::kInternal);
}

TEST(WorkerReply, CarriesResultsAndStatuses) {
  StatusOr<json> result = DecodeWorkerReply(Parse(EncodeWorkerReply(json::object({{"a", 1}})).dump()));
  ASSERT_TRUE(result.ok());
  EXPECT_EQ((*result)["a"], 1);
  StatusOr<json> failure =
      DecodeWorkerReply(Parse(EncodeWorkerReply(Status::Invalid("/system/A/1/0", "must be a number")).dump()));
  EXPECT_EQ(failure.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(failure.status().field(), "/system/A/1/0");
  EXPECT_EQ(failure.status().message(), "must be a number");
  EXPECT_EQ(DecodeWorkerReply(Parse(R"({"error": {"code": 3}})")).status().code(), StatusCode::kInternal);
  EXPECT_EQ(DecodeWorkerReply(Parse(R"({"neither": 1})")).status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace drc::operations
