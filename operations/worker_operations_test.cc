#include "operations/worker_operations.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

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

// One job through the bytes of the wire both ways, as drcd and the worker
// exchange it.
StatusOr<WorkerMessage> RunMessage(WorkerState& worker, const WorkerMessage& job) {
  StatusOr<WorkerMessage> sent = DecodeWorkerMessage(EncodeWorkerMessage(job), JsonLimits{});
  if (!sent.ok()) return sent.status();
  StatusOr<WorkerMessage> reply = RunWorkerOperation(worker, *sent);
  if (!reply.ok()) return reply.status();
  return DecodeWorkerMessage(EncodeWorkerMessage(*reply), JsonLimits{});
}

// A job without numbers; the reply's body.
StatusOr<json> RunJson(WorkerState& worker, const json& job) {
  StatusOr<WorkerMessage> reply = RunMessage(worker, WorkerMessage{job, {}});
  if (!reply.ok()) return reply.status();
  return reply->body;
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
  StatusOr<json> reply = RunJson(
      worker, Parse(R"({"op": "scenario-count", "request": {"level": 0.85, "beta": 0.15, "dimension": 2}})"));
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  EXPECT_EQ((*reply)["simplified"], 35);
  EXPECT_EQ((*reply)["exact"], 22);
  // Request errors point into the request, not into the job.
  StatusOr<json> bad = RunJson(worker, Parse(R"({"op": "scenario-count", "request": {"level": 2,
                                                           "beta": 0.15, "dimension": 2}})"));
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().field(), "/level");
  // A solve gets the deadline as its time limit and still answers.
  StatusOr<json> solve = RunJson(worker, Parse(R"({"op": "solve", "deadline_ms": 5000, "request": {
      "variables": {"dimension": 1}, "objective": {"quadratic": {"H": [[2]], "c": [-2]}}}})"));
  ASSERT_TRUE(solve.ok()) << solve.status().ToString();
  EXPECT_EQ((*solve)["status"], "optimal");
  EXPECT_NEAR((*solve)["x"][0].get<double>(), 1, 1e-8);
}

TEST(RunWorkerOperation, MalformedJobsAndLateJobs) {
  WorkerState worker;
  EXPECT_EQ(RunJson(worker, Parse(R"({"op": "fly", "request": {}})")).status().code(),
            StatusCode::kInternal);
  EXPECT_EQ(RunJson(worker, Parse(R"({"request": {}})")).status().code(), StatusCode::kInternal);
  EXPECT_EQ(RunJson(worker, Parse(R"({"op": "mmd"})")).status().code(), StatusCode::kInternal);
  EXPECT_EQ(RunJson(worker, Parse(R"({"op": "mmd", "request": {}, "deadline_ms": 0})")).status().code(),
            StatusCode::kDeadlineExceeded);
  EXPECT_EQ(RunJson(worker, Parse(R"({"op": "controller.step", "request": {"x": [1, 2]},
                                                "controller_id": "c", "revision": 1})"))
                .status()
                .code(),
            StatusCode::kInternal);  // no state
}

TEST(RunWorkerOperation, CreateThenStepThroughTheProtocol) {
  WorkerState creator;
  StatusOr<WorkerMessage> created = RunMessage(
      creator, {json::object({{"op", "controller.create"}, {"request", Parse(kCreateBody)}, {"controller_id", "c-1"}}), {}});
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  StatusOr<api::ControllerView> view = api::DecodeControllerView(created->body["controller"]);
  ASSERT_TRUE(view.ok()) << view.status().ToString();
  EXPECT_EQ(view->id, "c-1");
  EXPECT_EQ(view->scenario_count, 35);
  StatusOr<ScenarioMatrix> scenarios = DecodeScenarioMatrix(created->body["scenarios"], created->numbers);
  ASSERT_TRUE(scenarios.ok()) << scenarios.status().ToString();
  EXPECT_EQ(scenarios->rows, 21);  // e(0..2N)
  EXPECT_EQ(scenarios->cols, 70);
  EXPECT_EQ(scenarios->values.size(), 21u * 70u);
  StatusOr<ControllerStateSnapshot> initial = DecodeState(created->body["state"], created->numbers);
  ASSERT_TRUE(initial.ok()) << initial.status().ToString();
  EXPECT_EQ(initial->step, 0);
  EXPECT_EQ(initial->nominal, std::vector<double>({10, 0}));
  EXPECT_FALSE(initial->has_plan);

  // What drcd sends first: the digest of the stored state, nothing stored.
  auto digest_job = [](std::int64_t revision, const ControllerStateSnapshot& state, json x) {
    return WorkerMessage{json::object({{"op", "controller.step"},
                                       {"request", {{"x", std::move(x)}}},
                                       {"controller_id", "c-1"},
                                       {"revision", revision},
                                       {"state_digest", StateDigest(state)},
                                       {"deadline_ms", 10000}}),
                         {}};
  };
  // What it sends on a miss: the state, the spec and the scenarios.
  auto full_job = [&](std::int64_t revision, const ControllerStateSnapshot& state, json x) {
    WorkerMessage job{json::object({{"op", "controller.step"},
                                    {"request", {{"x", std::move(x)}}},
                                    {"controller_id", "c-1"},
                                    {"revision", revision},
                                    {"spec_json", std::string(kCreateBody)},
                                    {"deadline_ms", 10000}}),
                      {}};
    job.body["state"] = EncodeState(state, &job.numbers);
    job.body["scenarios"] = EncodeScenarioMatrix(*scenarios, &job.numbers);
    return job;
  };

  // A fresh worker does not hold c-1: it asks for the state and stored parts.
  WorkerState worker;
  StatusOr<WorkerMessage> miss = RunMessage(worker, digest_job(1, *initial, {10, 0}));
  ASSERT_TRUE(miss.ok()) << miss.status().ToString();
  EXPECT_EQ(miss->body, json::object({{"cache_miss", true}}));
  EXPECT_TRUE(miss->numbers.empty());

  StatusOr<WorkerMessage> first = RunMessage(worker, full_job(1, *initial, {10, 0}));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->body["rebuilt"], true);
  StatusOr<api::StepResponse> response = api::DecodeStepResponse(first->body["response"]);
  ASSERT_TRUE(response.ok()) << response.status().ToString();
  EXPECT_EQ(response->status, "optimal");
  EXPECT_EQ(response->predicted_nominal.size(), 11u);
  StatusOr<ControllerStateSnapshot> after_first = DecodeState(first->body["state"], first->numbers);
  ASSERT_TRUE(after_first.ok()) << after_first.status().ToString();
  EXPECT_EQ(after_first->step, 1);
  EXPECT_TRUE(after_first->has_plan);

  // The next step (revision 2, the state just returned, stored) is served
  // from the worker's own state: only its digest is sent.
  StatusOr<WorkerMessage> second = RunMessage(worker, digest_job(2, *after_first, {9.2, -1.1}));
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(second->body["rebuilt"], false);
  EXPECT_EQ(second->body["restored"], false);
  StatusOr<ControllerStateSnapshot> after_second = DecodeState(second->body["state"], second->numbers);
  ASSERT_TRUE(after_second.ok());
  EXPECT_EQ(after_second->step, 2);
  // The same step on another worker, given everything, is the same bit for bit.
  WorkerState other;
  StatusOr<WorkerMessage> elsewhere = RunMessage(other, full_job(2, *after_first, {9.2, -1.1}));
  ASSERT_TRUE(elsewhere.ok()) << elsewhere.status().ToString();
  json expected_response = elsewhere->body["response"], held_response = second->body["response"];
  expected_response.erase("solve_time_ms");
  held_response.erase("solve_time_ms");
  EXPECT_EQ(held_response, expected_response);
  EXPECT_EQ(elsewhere->numbers, second->numbers);
  // A digest of another state at that revision (drcd stored the other
  // worker's answer) is a miss, not a step from the wrong state.
  ControllerStateSnapshot different = *after_second;
  different.nominal[0] += 1e-12;
  StatusOr<WorkerMessage> not_held = RunMessage(worker, digest_job(3, different, {8, -1}));
  ASSERT_TRUE(not_held.ok());
  EXPECT_EQ(not_held->body, json::object({{"cache_miss", true}}));

  // Reset through the protocol.
  StatusOr<WorkerMessage> reset = RunMessage(worker, {json::object({{"op", "controller.reset"},
                                                                    {"request", {{"initial_state", {10, 0}}}},
                                                                    {"controller_id", "c-1"},
                                                                    {"revision", 3}}),
                                                      {}});
  ASSERT_TRUE(reset.ok()) << reset.status().ToString();
  EXPECT_EQ(reset->body["controller"]["step"], 0);
  StatusOr<ControllerStateSnapshot> after_reset = DecodeState(reset->body["state"], reset->numbers);
  ASSERT_TRUE(after_reset.ok());
  EXPECT_FALSE(after_reset->has_plan);
  // The user's bad measurement names its field.
  EXPECT_EQ(RunMessage(worker, digest_job(4, *after_reset, {1, 2, 3})).status().field(), "/x");
  // Both the state and its digest, or neither, is the daemon's bug.
  WorkerMessage both = full_job(4, *after_reset, {10, 0});
  both.body["state_digest"] = StateDigest(*after_reset);
  EXPECT_EQ(RunMessage(worker, both).status().code(), StatusCode::kInternal);
}

TEST(WorkerMessage, CarriesTheNumbersBitForBit) {
  WorkerMessage message;
  message.body = {{"text", std::string("a\0b", 3)}};
  const std::vector<double> values = {-0.0, 4.9e-324, 1.0 / 3, -1e308};
  message.body["values"] = AppendNumbers(values, &message.numbers);
  message.body["empty"] = AppendNumbers({}, &message.numbers);
  const std::string bytes = EncodeWorkerMessage(message);
  EXPECT_EQ(bytes.size(), message.body.dump().size() + 1 + 4 * 8) << "the text, a NUL and 8 bytes per number";
  StatusOr<WorkerMessage> back = DecodeWorkerMessage(bytes, JsonLimits{});
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->body, message.body) << "a NUL in a string is escaped in the text";
  StatusOr<std::vector<double>> read = ReadNumbers(back->body["values"], back->numbers, "values");
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ASSERT_EQ(read->size(), 4u);
  EXPECT_TRUE(std::signbit((*read)[0]));
  EXPECT_EQ((*read)[1], 4.9e-324);
  EXPECT_EQ((*read)[2], 1.0 / 3);
  EXPECT_TRUE(ReadNumbers(back->body["empty"], back->numbers, "empty")->empty());
  // Without numbers the payload is the JSON text alone.
  EXPECT_EQ(EncodeWorkerMessage(WorkerMessage{{{"a", 1}}, {}}), R"({"a":1})");

  // Malformed messages are drcd's or the worker's bug: kInternal, named.
  EXPECT_EQ(DecodeWorkerMessage(bytes.substr(0, bytes.size() - 3), JsonLimits{}).status().code(),
            StatusCode::kInternal);
  EXPECT_EQ(DecodeWorkerMessage(std::string("{}\0", 3), JsonLimits{}).status().code(), StatusCode::kInternal);
  EXPECT_EQ(DecodeWorkerMessage("{", JsonLimits{}).status().code(), StatusCode::kInternal);
  const json past = {{"offset", 2}, {"count", 3}};
  StatusOr<std::vector<double>> out_of_range = ReadNumbers(past, back->numbers, "state/plan");
  EXPECT_EQ(out_of_range.status().code(), StatusCode::kInternal);
  EXPECT_NE(out_of_range.status().message().find("state/plan"), std::string::npos);
  EXPECT_FALSE(ReadNumbers(json::array({1, 2}), back->numbers, "plan").ok()) << "a JSON array is not a reference";
  EXPECT_FALSE(ReadNumbers(json{{"offset", -1}, {"count", 1}}, back->numbers, "plan").ok());
  const std::vector<double> infinite = {std::numeric_limits<double>::infinity()};
  EXPECT_FALSE(ReadNumbers(json{{"offset", 0}, {"count", 1}}, infinite, "plan").ok());
}

TEST(RunWorkerOperation, ExperimentChunk) {
  json request = Parse(kCreateBody);
  request["constraints"][0]["method"] = {{"name", "scenario"}};
  request["plant"] = {{"mismatch_lambda", 0.1}};
  request["runs"] = 3;
  request["steps"] = 2;
  WorkerState worker;
  StatusOr<json> chunk = RunJson(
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
  EXPECT_EQ(RunJson(worker, json::object({{"op", "experiment.chunk"},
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
