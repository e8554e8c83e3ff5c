// Tests of the ExperimentRunner against a real store in a temporary data dir
// and two real solver workers (drcd --worker).
#include "server/daemon/experiment_runner.h"

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "operations/controller_operations.h"
#include "server/daemon/daemon_test_support.h"
#include "server/http/metrics.h"
#include "server/store/store.h"

namespace drc::daemon {
namespace {

constexpr const char* kOwner = "owner-hash-alice";

// examples/experiment-small.json with eight runs of six steps.
nlohmann::json ExperimentRequest() {
  nlohmann::json request = testing::ControllerBody(10, 34);
  request["plant"] = {{"mismatch_lambda", 0.1}};
  request["runs"] = 8;
  request["steps"] = 6;
  return request;
}

class ExperimentFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    workers_.Start("drc_experiments", 2);
    StatusOr<std::unique_ptr<store::Store>> store = store::OpenStore(workers_.data_dir());
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    store_ = std::move(*store);
    Restart(kQuietBeforeSecondChunk);
  }
  void TearDown() override {
    experiments_.reset();
    store_.reset();
  }
  // A runner that pairs chunks after `quiet` without interactive work.
  void Restart(std::chrono::milliseconds quiet) {
    experiments_.reset();
    experiments_ = std::make_unique<ExperimentRunner>(*store_, workers_.runner(), Quota{}, quiet);
    ASSERT_TRUE(experiments_->Start().ok());
  }
  // Creates the experiment and waits for it to end; its final JSON.
  nlohmann::json RunToTheEnd(const nlohmann::json& request) {
    StatusOr<nlohmann::json> created = experiments_->Create(kOwner, request, testing::Soon());
    EXPECT_TRUE(created.ok()) << created.status().ToString();
    if (!created.ok()) return {};
    const std::string id = created->at("id");
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < give_up) {
      StatusOr<nlohmann::json> now = experiments_->Get(kOwner, id);
      EXPECT_TRUE(now.ok());
      if (!now.ok()) return {};
      if (now->at("status") != "queued" && now->at("status") != "running") return *now;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "experiment " << id << " did not end";
    return {};
  }
  double BatchJobsOf(int worker) { return metrics_.worker_jobs_total.Value({std::to_string(worker), "batch"}); }

  testing::WorkersAndDataDir workers_;
  http::DrcdMetrics& metrics_ = workers_.metrics();
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<ExperimentRunner> experiments_;
};

TEST_F(ExperimentFixture, WithNoInteractiveWorkAnExperimentRunsOnBothWorkersAndGivesTheSerialResult) {
  // No quiet needed (the create request's own validation job is
  // interactive, and the whole experiment takes a fraction of a second).
  Restart(std::chrono::milliseconds(0));
  const nlohmann::json request = ExperimentRequest();
  const nlohmann::json done = RunToTheEnd(request);
  ASSERT_EQ(done.value("status", ""), "done") << done.dump();
  EXPECT_EQ(done.at("runs_done"), 8);
  EXPECT_GT(BatchJobsOf(0), 0) << "worker 0 ran no run";
  EXPECT_GT(BatchJobsOf(1), 0) << "worker 1 ran no run";
  EXPECT_GE(BatchJobsOf(0) + BatchJobsOf(1), 8);
  EXPECT_GT(metrics_.experiment_runs_total.Value({"2"}), 0) << "no two runs were in flight at once";

  // The same runs one after another in this process, aggregated: the
  // result must not depend on which worker ran which run, or when.
  StatusOr<api::ExperimentCreateRequest> decoded = api::DecodeExperimentCreateRequest(request);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  std::vector<api::ClosedLoopRunModel> runs;
  for (int run = 0; run < 8; ++run) {
    // As the runner asks for them: the first runs with their trajectories.
    const operations::ExperimentChunkOptions options{run < api::kTrajectorySampleRuns,
                                                     api::kTrajectorySampleValuesPerRun, {}};
    StatusOr<operations::ExperimentChunk> chunk = operations::RunExperimentChunk(*decoded, run, 1, options);
    ASSERT_TRUE(chunk.ok()) << chunk.status().ToString();
    ASSERT_EQ(chunk->runs.size(), 1u);
    runs.push_back(chunk->runs[0]);
  }
  StatusOr<api::ClosedLoopResultModel> serial = operations::AggregateClosedLoopRuns(runs);
  ASSERT_TRUE(serial.ok());
  // (All but the solve times, which are measured.)
  nlohmann::json expected = api::Encode(*serial), result = done.at("result");
  for (nlohmann::json* side : {&expected, &result}) {
    side->erase("solve_time_p50_ms");
    side->erase("solve_time_p99_ms");
  }
  EXPECT_EQ(result, expected);
}

TEST_F(ExperimentFixture, WhileInteractiveWorkGoesOnAnExperimentKeepsToOneChunkAtATime) {
  // A control loop stepping every 50 ms keeps the pool from being quiet:
  // the experiment never holds both workers, so every step finds one free
  // and none waits behind experiment runs.
  std::atomic<bool> stepping{true};
  std::atomic<int> slow_steps{0}, steps{0};
  std::thread loop([&] {
    const nlohmann::json tighten = nlohmann::json::parse(
        R"({"constraint": {"type": "linear", "a": [0, 1], "b": 3},
            "scenarios": [[0.1, 0.2], [-0.3, 0.1], [0.2, -0.1]], "method": {"name": "gradient", "epsilon": 0.1}})");
    while (stepping) {
      const auto start = std::chrono::steady_clock::now();
      StatusOr<nlohmann::json> answer = workers_.runner().Run({{"op", "tighten"}, {"request", tighten}},
                                                     {pool::JobPriority::kInteractive,
                                                      std::chrono::steady_clock::now() + std::chrono::seconds(30), ""});
      EXPECT_TRUE(answer.ok()) << answer.status().ToString();
      ++steps;
      if (std::chrono::steady_clock::now() - start > std::chrono::milliseconds(500)) ++slow_steps;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const nlohmann::json done = RunToTheEnd(ExperimentRequest());
  stepping = false;
  loop.join();
  ASSERT_EQ(done.value("status", ""), "done") << done.dump();
  EXPECT_GT(steps.load(), 0);
  EXPECT_EQ(slow_steps.load(), 0);
  // Never two chunks at once.
  EXPECT_EQ(metrics_.experiment_runs_total.Value({"1"}), 8);
  EXPECT_EQ(metrics_.experiment_runs_total.Value({"2"}), 0);
}

}  // namespace
}  // namespace drc::daemon
