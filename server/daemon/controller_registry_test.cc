// Tests of the ControllerRegistry's idempotent steps and resets and of the
// per-token quotas, against a real store in a temporary data dir and real
// solver workers (drcd --worker).
#include "server/daemon/controller_registry.h"

#include <stdlib.h>

#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "api/controller_codec.h"
#include "operations/controller_operations.h"
#include "server/daemon/daemon_test_support.h"
#include "server/http/metrics.h"
#include "server/pool/worker_pool.h"

namespace drc::daemon {
namespace {

constexpr const char* kOwner = "owner-hash-alice";

nlohmann::json ControllerRequest() { return testing::ControllerBody(5, 10); }

using testing::Soon;

// A data dir, a store on it, a worker and the registry, reopened at will
// (as a restarted drcd would), the data dir kept.
class RegistryFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    workers_.Start("drc_registry", 1);
    Open();
  }
  void TearDown() override {
    registry_.reset();
    store_.reset();
  }
  void Open(std::int64_t max_controllers = 0) {
    registry_.reset();
    store_.reset();
    StatusOr<std::unique_ptr<store::Store>> store = store::OpenStore(workers_.data_dir());
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    store_ = std::move(*store);
    registry_ = std::make_unique<ControllerRegistry>(*store_, workers_.runner(),
                                                     Quota{max_controllers, [this] { ++rejections_; }});
  }
  std::string Create() {
    StatusOr<nlohmann::json> created = registry_->Create(kOwner, ControllerRequest(), Soon());
    EXPECT_TRUE(created.ok()) << created.status().ToString();
    return created.ok() ? created->at("id").get<std::string>() : "";
  }

  testing::WorkersAndDataDir workers_;
  http::DrcdMetrics& metrics_ = workers_.metrics();
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<ControllerRegistry> registry_;
  int rejections_ = 0;
};

TEST(IdempotencyKey, TheContractsPatternOnly) {
  for (const char* good : {"a", "step-0001", "A.b_c~d-9", "0123456789012345678901234567890123456789012345678901234567890123"}) {
    EXPECT_TRUE(CheckIdempotencyKey(good).ok()) << good;
  }
  for (const char* bad : {"", "has space", "semi;colon", "slash/", "\xc3\xa9",
                          "01234567890123456789012345678901234567890123456789012345678901234"}) {
    Status status = CheckIdempotencyKey(bad);
    ASSERT_FALSE(status.ok()) << bad;
    EXPECT_EQ(status.field(), kIdempotencyKeyField);
  }
}

TEST_F(RegistryFixture, AKeyedStepRepeatedIsTheStoredAnswerAlsoAfterARestart) {
  const std::string id = Create();
  const nlohmann::json x0 = {{"x", {10, 0}}};
  const nlohmann::json x1 = {{"x", {9.5, 0.25}}};
  StatusOr<ControllerAnswer> first = registry_->IdempotentStep(kOwner, id, x0, Soon(), "k-0");
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_FALSE(first->replayed);
  EXPECT_EQ(first->body.at("step"), 0);

  StatusOr<ControllerAnswer> repeat = registry_->IdempotentStep(kOwner, id, x0, Soon(), "k-0");
  ASSERT_TRUE(repeat.ok());
  EXPECT_TRUE(repeat->replayed);
  EXPECT_EQ(repeat->body.dump(), first->body.dump());
  EXPECT_EQ(registry_->Get(kOwner, id)->at("step"), 1) << "the repeat took a second step";

  // The same key with another body, or on a reset, is not the same request.
  StatusOr<ControllerAnswer> other = registry_->IdempotentStep(kOwner, id, x1, Soon(), "k-0");
  ASSERT_FALSE(other.ok());
  EXPECT_EQ(other.status().field(), kIdempotencyKeyField);
  StatusOr<ControllerAnswer> as_reset =
      registry_->IdempotentReset(kOwner, id, {{"initial_state", {10, 0}}}, Soon(), "k-0");
  ASSERT_FALSE(as_reset.ok());
  EXPECT_EQ(as_reset.status().field(), kIdempotencyKeyField);

  StatusOr<ControllerAnswer> second = registry_->IdempotentStep(kOwner, id, x1, Soon(), "k-1");
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->body.at("step"), 1);

  Open();  // a restarted daemon: new store connection, new registry
  StatusOr<ControllerAnswer> after = registry_->IdempotentStep(kOwner, id, x1, Soon(), "k-1");
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_TRUE(after->replayed);
  EXPECT_EQ(after->body.dump(), second->body.dump());
  // Unkeyed steps are never replayed, and continue from the stored state.
  StatusOr<nlohmann::json> third = registry_->Step(kOwner, id, x1, Soon());
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third->at("step"), 2);
  // Another owner's controller is not found, key or not.
  EXPECT_EQ(registry_->IdempotentStep("owner-hash-bob", id, x1, Soon(), "k-1").status().code(),
            StatusCode::kNotFound);
}

TEST_F(RegistryFixture, EachStepIsTimedWhereItsTimeGoes) {
  // Three steps and a replayed one: three of each controller histogram (a
  // replay runs nothing), each part within the whole, the worker's queue
  // wait and solve counted per job.
  const std::string id = Create();
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(registry_->Step(kOwner, id, {{"x", {10, 0}}}, Soon()).ok());
  ASSERT_TRUE(registry_->IdempotentStep(kOwner, id, {{"x", {9, 0}}}, Soon(), "k-0").ok());
  ASSERT_TRUE(registry_->IdempotentStep(kOwner, id, {{"x", {9, 0}}}, Soon(), "k-0")->replayed);
  const http::LabelValues step = {"controller.step"};
  EXPECT_EQ(metrics_.store_write_seconds.Count(step), 4u);
  EXPECT_EQ(metrics_.controller_operation_duration_seconds.Count(step), 4u);
  EXPECT_GE(metrics_.queue_wait_seconds.Count(step), 4u);
  EXPECT_EQ(metrics_.queue_wait_seconds.Count(step), metrics_.solve_duration_seconds.Count(step));
  const double whole = metrics_.controller_operation_duration_seconds.Sum(step);
  EXPECT_GT(metrics_.store_write_seconds.Sum(step), 0);
  EXPECT_LT(metrics_.store_write_seconds.Sum(step) + metrics_.solve_duration_seconds.Sum(step) +
                metrics_.queue_wait_seconds.Sum(step),
            whole);
}

TEST_F(RegistryFixture, AKeyedResetIsAppliedOnce) {
  const std::string id = Create();
  int observed = 0;
  registry_->SetResetObserver([&observed, &id](const std::string& reset_id) { observed += reset_id == id ? 1 : 100; });
  const nlohmann::json reset = {{"initial_state", {10, 0}}};
  StatusOr<ControllerAnswer> first = registry_->IdempotentReset(kOwner, id, reset, Soon(), "r-0");
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(registry_->Step(kOwner, id, {{"x", {10, 0}}}, Soon()).ok());
  StatusOr<ControllerAnswer> repeat = registry_->IdempotentReset(kOwner, id, reset, Soon(), "r-0");
  ASSERT_TRUE(repeat.ok());
  EXPECT_TRUE(repeat->replayed);
  EXPECT_EQ(repeat->body.dump(), first->body.dump());
  EXPECT_EQ(registry_->Get(kOwner, id)->at("step"), 1) << "the repeated reset was applied again";
  EXPECT_EQ(observed, 1) << "the reset observer (DDS seq history) saw the reset once";
}

TEST_F(RegistryFixture, TheEventHubSeesEveryAppliedStepResetAndDeleteOnce) {
  ControllerEventHub hub;
  registry_->SetEventHub(&hub);
  const std::string id = Create();
  StatusOr<nlohmann::json> described = registry_->Describe(kOwner, id);
  ASSERT_TRUE(described.ok()) << described.status().ToString();
  EXPECT_EQ(described->at("body").at("horizon"), described->at("horizon")) << "the body is the create request's";
  EXPECT_FALSE(described->at("body").contains("deadline_ms"));
  EXPECT_EQ(registry_->Describe("someone else", id).status().code(), StatusCode::kNotFound);
  StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open(id, *described);
  ASSERT_TRUE(stream.ok());

  std::string text;
  auto read = [&] {
    for (int pulls = 0; pulls < 20; ++pulls) {
      std::optional<std::string> piece = (*stream)->Next(std::chrono::milliseconds(10));
      if (!piece.has_value()) return false;
      text += *piece;
    }
    return true;
  };
  StatusOr<ControllerAnswer> first = registry_->IdempotentStep(kOwner, id, {{"x", {10, 0}}}, Soon(), "s-0");
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  // A replayed answer and a failed step are no steps: no events.
  ASSERT_TRUE(registry_->IdempotentStep(kOwner, id, {{"x", {10, 0}}}, Soon(), "s-0").ok());
  ASSERT_FALSE(registry_->Step(kOwner, id, {{"x", {1, 2, 3}}}, Soon()).ok());
  // Read before the reset, which discards the steps nobody read yet.
  EXPECT_TRUE(read());
  ASSERT_TRUE(registry_->Reset(kOwner, id, {{"initial_state", {5, 0}}}, Soon()).ok());
  EXPECT_TRUE(read()) << "the stream ended before the controller was deleted";
  ASSERT_TRUE(registry_->Delete(kOwner, id).ok());
  EXPECT_FALSE(read()) << "the stream did not end with the delete";
  std::vector<std::string> names;
  std::vector<nlohmann::json> data;
  for (size_t at = text.find("event: "); at != std::string::npos; at = text.find("event: ", at + 1)) {
    names.push_back(text.substr(at + 7, text.find('\n', at) - at - 7));
    const size_t data_at = text.find("data: ", at) + 6;
    data.push_back(nlohmann::json::parse(text.substr(data_at, text.find('\n', data_at) - data_at)));
  }
  ASSERT_EQ(names, (std::vector<std::string>{"controller", "step", "reset", "deleted"}));
  nlohmann::json expected_step = first->body;
  expected_step["x"] = {10, 0};
  EXPECT_EQ(data[1], expected_step) << "the step event is the answer plus the measured state";
  EXPECT_EQ(data[2].at("nominal_state"), nlohmann::json({5, 0}));
  EXPECT_EQ(data[3].at("id"), id);
}

TEST_F(RegistryFixture, AFailedKeyedStepIsNotStoredAndItsRepeatRunsAgain) {
  const std::string id = Create();
  StatusOr<ControllerAnswer> wrong = registry_->IdempotentStep(kOwner, id, {{"x", {1, 2, 3}}}, Soon(), "k-0");
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.status().code(), StatusCode::kInvalidArgument);
  // The key is free: a correct request under it is a first step.
  StatusOr<ControllerAnswer> right = registry_->IdempotentStep(kOwner, id, {{"x", {10, 0}}}, Soon(), "k-0");
  ASSERT_TRUE(right.ok()) << right.status().ToString();
  EXPECT_FALSE(right->replayed);
  EXPECT_EQ(right->body.at("step"), 0);
}

TEST_F(RegistryFixture, StepsAlternatingBetweenWorkersAreTheInProcessSteps) {
  // A second registry on the same store with a worker of its own: its
  // steps find the first worker's copy stale and the first worker then
  // finds its own stale, so every step after the first two goes through a
  // cache miss and the stored state. The inputs must equal, bit for bit,
  // those of one controller stepped in process.
  pool::WorkerPoolOptions options;
  options.workers = 1;
  options.worker_argv = {DRC_DRCD, "--worker"};
  StatusOr<std::unique_ptr<pool::WorkerPool>> other_pool = pool::WorkerPool::Start(options);
  ASSERT_TRUE(other_pool.ok()) << other_pool.status().ToString();
  JobRunner other_runner(**other_pool, metrics_);
  ControllerRegistry other(*store_, other_runner, Quota{0, [] {}});

  StatusOr<api::ControllerCreateRequest> request = api::DecodeControllerCreateRequest(ControllerRequest());
  ASSERT_TRUE(request.ok());
  StatusOr<operations::BuiltController> in_process = operations::BuildController(*request);
  ASSERT_TRUE(in_process.ok()) << in_process.status().ToString();
  const std::string id = Create();
  Eigen::Vector2d x(10, 0);
  const Eigen::Matrix2d A = (Eigen::Matrix2d() << 1, 1, 0, 1).finished();
  const Eigen::Vector2d B(0.5, 1);
  for (int k = 0; k < 6; ++k) {
    SCOPED_TRACE(k);
    ControllerRegistry& registry = k % 2 == 0 ? *registry_ : other;
    StatusOr<nlohmann::json> remote = registry.Step(kOwner, id, {{"x", {x[0], x[1]}}}, Soon());
    ASSERT_TRUE(remote.ok()) << remote.status().ToString();
    StatusOr<ControlStep> local = in_process->controller->Step(x);
    ASSERT_TRUE(local.ok());
    ASSERT_EQ(remote->at("step"), k);
    const double u = remote->at("u").at(0).get<double>();
    EXPECT_EQ(u, local->u[0]) << "the stored state must step exactly as the in-memory one";
    x = A * x + B * u;
  }
  (*other_pool)->Shutdown(std::chrono::seconds(5));
}

TEST_F(RegistryFixture, TheControllerQuotaRefusesAndCountsItsRefusals) {
  Open(2);
  const std::string first = Create();
  Create();
  StatusOr<nlohmann::json> third = registry_->Create(kOwner, ControllerRequest(), Soon());
  ASSERT_FALSE(third.ok());
  EXPECT_EQ(third.status().code(), StatusCode::kQuotaExceeded);
  EXPECT_EQ(rejections_, 1);
  EXPECT_TRUE(registry_->Create("owner-hash-bob", ControllerRequest(), Soon()).ok());
  ASSERT_TRUE(registry_->Delete(kOwner, first).ok());
  EXPECT_TRUE(registry_->Create(kOwner, ControllerRequest(), Soon()).ok());
  EXPECT_EQ(rejections_, 1);
}

}  // namespace
}  // namespace drc::daemon
