#include "server/dds/dds_adapter.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/dds/dds_entities.h"
#include "api/dds/idl_codec.h"

namespace drc::server_dds {
namespace {

using namespace std::chrono_literals;

// A service with known answers: u = -0.5 x_0 for controller "ctl", no
// other controller; a tightening answers robust_value = 2 * epsilon.
class ScriptedService : public DdsService {
 public:
  // Controllers whose measurements another replica answers.
  StatusOr<bool> Answers(const std::string& controller_id) override {
    std::lock_guard<std::mutex> lock(mutex);
    return answered_elsewhere.count(controller_id) == 0;
  }
  StatusOr<api::StepResponse> Step(const std::string& controller_id, const api::StepRequest& request,
                                   std::chrono::steady_clock::time_point) override {
    ++steps;
    if (controller_id != "ctl") return Status(StatusCode::kNotFound, "no controller " + controller_id);
    api::StepResponse response;
    response.step = steps - 1;
    response.u = {-0.5 * request.x[0]};
    response.v = {0.25};
    response.status = "optimal";
    response.solve_time_ms = 1.5;
    response.iterations = 7;
    response.solver = "sqp";
    response.kkt_residual = 2.5e-9;
    return response;
  }
  StatusOr<api::TightenResponse> Tighten(const api::TightenRequest& request,
                                         std::chrono::steady_clock::time_point) override {
    ++tightenings;
    api::TightenResponse response;
    response.epsilon = request.method.epsilon;
    response.scenario_count = static_cast<int>(request.scenarios.size());
    for (const api::Vector& x : request.points) {
      api::TightenPoint point;
      point.x = x;
      point.robust_value = 2 * request.method.epsilon;
      point.satisfied = false;
      response.points.push_back(point);
    }
    return response;
  }
  std::atomic<int> steps{0};
  std::atomic<int> tightenings{0};
  std::mutex mutex;
  std::set<std::string> answered_elsewhere;
};

// The plant's side of the topics, in this process and domain.
class TestClient {
 public:
  explicit TestClient(std::uint32_t domain) {
    participant_ = dds_create_participant(domain, nullptr, nullptr);
    EXPECT_GT(participant_, 0) << dds_strretcode(participant_);
    dds_qos_t* qos = api::dds::CreateControlQos();
    StatusOr<api::dds::DrcTopics> topics = api::dds::CreateTopics(participant_, qos);
    EXPECT_TRUE(topics.ok());
    state_writer_ = dds_create_writer(participant_, topics->state, qos, nullptr);
    control_reader_ = dds_create_reader(participant_, topics->control, qos, nullptr);
    tighten_writer_ = dds_create_writer(participant_, topics->tighten_request, qos, nullptr);
    reply_reader_ = dds_create_reader(participant_, topics->tighten_reply, qos, nullptr);
    for (dds_entity_t entity : {state_writer_, control_reader_, tighten_writer_, reply_reader_}) {
      EXPECT_GT(entity, 0) << dds_strretcode(entity);
    }
    dds_delete_qos(qos);
  }
  ~TestClient() { EXPECT_EQ(dds_delete(participant_), DDS_RETCODE_OK); }

  bool Matched() {
    dds_publication_matched_status_t state{}, tighten{};
    EXPECT_EQ(dds_get_publication_matched_status(state_writer_, &state), DDS_RETCODE_OK);
    EXPECT_EQ(dds_get_publication_matched_status(tighten_writer_, &tighten), DDS_RETCODE_OK);
    return state.current_count > 0 && tighten.current_count > 0;
  }
  void SendState(const api::dds::StateMeasurementValues& measurement) {
    const drc_StateMeasurement sample = measurement.View();
    ASSERT_GE(dds_write(state_writer_, &sample), 0);
  }
  void Send(const api::dds::TightenRequestValues& request) {
    const drc_TightenRequest sample = request.View();
    ASSERT_GE(dds_write(tighten_writer_, &sample), 0);
  }
  std::optional<api::dds::ControlActionValues> NextAction(std::chrono::milliseconds within) {
    return Next<drc_ControlAction, api::dds::ControlActionValues>(control_reader_, within, api::dds::DecodeControlAction);
  }
  std::optional<api::dds::TightenReplyValues> NextReply(std::chrono::milliseconds within) {
    return Next<drc_TightenReply, api::dds::TightenReplyValues>(reply_reader_, within, api::dds::DecodeTightenReply);
  }

 private:
  template <typename Sample, typename Values, typename Decode>
  std::optional<Values> Next(dds_entity_t reader, std::chrono::milliseconds within, Decode decode) {
    const auto until = std::chrono::steady_clock::now() + within;
    while (std::chrono::steady_clock::now() < until) {
      void* samples[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t taken = dds_take(reader, samples, &info, 1, 1);
      EXPECT_GE(taken, 0) << dds_strretcode(taken);
      if (taken > 0) {
        std::optional<Values> values;
        if (info.valid_data) values = decode(*static_cast<const Sample*>(samples[0]));
        EXPECT_EQ(dds_return_loan(reader, samples, 1), DDS_RETCODE_OK);
        if (values) return values;
        continue;
      }
      std::this_thread::sleep_for(2ms);
    }
    return std::nullopt;
  }
  dds_entity_t participant_, state_writer_, control_reader_, tighten_writer_, reply_reader_;
};

class DdsAdapterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    DdsAdapterOptions options;
    // A domain of its own per process: tests of other binaries may run at once.
    // 100..149; the shell tests use 60..99 and 150..229.
    options.domain_id = 100 + static_cast<std::uint32_t>(getpid() % 50);
    options.dispatchers = 2;
    domain_ = options.domain_id;
    DdsObserver observer;
    observer.dropped = [this](const std::string& reason) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++dropped_[reason];
    };
    StatusOr<std::unique_ptr<DdsAdapter>> adapter = DdsAdapter::Start(options, service_, observer);
    ASSERT_TRUE(adapter.ok()) << adapter.status().ToString();
    adapter_ = std::move(*adapter);
    client_ = std::make_unique<TestClient>(options.domain_id);
    for (int i = 0; i < 500 && !client_->Matched(); ++i) std::this_thread::sleep_for(10ms);
    ASSERT_TRUE(client_->Matched());
  }
  void TearDown() override {
    client_.reset();
    if (adapter_) adapter_->Stop();
  }
  int Dropped(const std::string& reason) {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_[reason];
  }

  ScriptedService service_;
  std::uint32_t domain_ = 0;
  std::unique_ptr<DdsAdapter> adapter_;
  std::unique_ptr<TestClient> client_;
  std::mutex mutex_;
  std::map<std::string, int> dropped_;
};

TEST_F(DdsAdapterTest, AMeasurementIsAnsweredWithItsSeqAndTheServicesStep) {
  client_->SendState({"ctl", 1, {10.0, 0.0}});
  std::optional<api::dds::ControlActionValues> action = client_->NextAction(5s);
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->controller_id, "ctl");
  EXPECT_EQ(action->seq, 1u);
  EXPECT_THAT(action->u, ::testing::ElementsAre(-5.0));
  EXPECT_EQ(action->status, "optimal");
  EXPECT_EQ(action->solve_time_ms, 1.5);
  EXPECT_EQ(action->iterations, 7u);
  EXPECT_EQ(action->solver, "sqp");
  EXPECT_EQ(action->kkt_residual, 2.5e-9);
  EXPECT_TRUE(adapter_->Describe().participant_alive);
  EXPECT_EQ(adapter_->Describe().control_subscribers, 1);
}

TEST_F(DdsAdapterTest, UnknownControllerAndBadDataGetAnErrorStatusNotACrash) {
  client_->SendState({"nope", 1, {1.0}});
  std::optional<api::dds::ControlActionValues> unknown = client_->NextAction(5s);
  ASSERT_TRUE(unknown.has_value());
  EXPECT_EQ(unknown->status, "unknown_controller");
  EXPECT_TRUE(unknown->u.empty());

  client_->SendState({"ctl", 2, {1.0, std::numeric_limits<double>::quiet_NaN()}});
  std::optional<api::dds::ControlActionValues> invalid = client_->NextAction(5s);
  ASSERT_TRUE(invalid.has_value());
  EXPECT_EQ(invalid->status, "invalid_argument");
  EXPECT_EQ(invalid->error_field, "/x/1");
  EXPECT_EQ(service_.steps.load(), 1) << "only the unknown controller reached the service";
  EXPECT_EQ(Dropped("invalid"), 1);
}

TEST_F(DdsAdapterTest, TheSameSeqIsAnsweredAgainWithoutASolveAndAnOlderOneIsAnsweredStale) {
  client_->SendState({"ctl", 5, {4.0}});
  ASSERT_TRUE(client_->NextAction(5s).has_value());
  client_->SendState({"ctl", 5, {4.0}});
  std::optional<api::dds::ControlActionValues> again = client_->NextAction(5s);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->seq, 5u);
  EXPECT_THAT(again->u, ::testing::ElementsAre(-2.0));
  EXPECT_EQ(service_.steps.load(), 1);

  client_->SendState({"ctl", 3, {8.0}});
  std::optional<api::dds::ControlActionValues> stale = client_->NextAction(5s);
  ASSERT_TRUE(stale.has_value());
  EXPECT_EQ(stale->seq, 3u);
  EXPECT_EQ(stale->status, "stale");
  EXPECT_TRUE(stale->u.empty());
  EXPECT_EQ(stale->error_field, "/seq");
  EXPECT_EQ(Dropped("stale"), 1);
  EXPECT_EQ(service_.steps.load(), 1);
}

TEST_F(DdsAdapterTest, AHostileHighestSeqMakesThePlantStaleUntilAResetForgetsIt) {
  const std::uint64_t highest = std::numeric_limits<std::uint64_t>::max();
  client_->SendState({"ctl", highest, {2.0}});  // any participant of the domain
  std::optional<api::dds::ControlActionValues> hostile = client_->NextAction(5s);
  ASSERT_TRUE(hostile.has_value());
  EXPECT_EQ(hostile->seq, highest);
  EXPECT_EQ(hostile->status, "optimal");

  client_->SendState({"ctl", 7, {4.0}});
  std::optional<api::dds::ControlActionValues> stale = client_->NextAction(5s);
  ASSERT_TRUE(stale.has_value());
  EXPECT_EQ(stale->seq, 7u);
  EXPECT_EQ(stale->status, "stale");
  EXPECT_THAT(stale->error_message, ::testing::HasSubstr("18446744073709551615"));

  adapter_->ForgetSeqHistory("ctl");  // what an HTTP reset of ctl does
  client_->SendState({"ctl", 0, {4.0}});
  std::optional<api::dds::ControlActionValues> answered = client_->NextAction(5s);
  ASSERT_TRUE(answered.has_value());
  EXPECT_EQ(answered->seq, 0u);
  EXPECT_EQ(answered->status, "optimal");
  EXPECT_THAT(answered->u, ::testing::ElementsAre(-2.0));
  EXPECT_EQ(service_.steps.load(), 2) << "the hostile seq and the plant's seq 0";
}

TEST_F(DdsAdapterTest, AnIdOverTheLengthLimitIsNotAnsweredNorStored) {
  client_->SendState({std::string(api::dds::kMaxControllerIdLength + 1, 'c'), 1, {1.0}});
  client_->SendState({"ctl", 1, {6.0}});
  std::optional<api::dds::ControlActionValues> action = client_->NextAction(5s);
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->controller_id, "ctl") << "the long id got no answer";
  EXPECT_THAT(action->u, ::testing::ElementsAre(-3.0));
  EXPECT_EQ(Dropped("invalid"), 1);
  EXPECT_EQ(service_.steps.load(), 1);
}

TEST_F(DdsAdapterTest, AControllerThatAnotherReplicaAnswersIsNotAnsweredHereUntilItPassesHere) {
  {
    std::lock_guard<std::mutex> lock(service_.mutex);
    service_.answered_elsewhere.insert("ctl");
  }
  client_->SendState({"ctl", 1, {10.0}});
  client_->SendState({"nope", 1, {1.0}});
  // "nope" is answered here (unknown_controller), and after it nothing:
  // the measurement of ctl was dropped, not queued behind.
  std::optional<api::dds::ControlActionValues> first = client_->NextAction(5s);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->controller_id, "nope");
  EXPECT_FALSE(client_->NextAction(300ms).has_value()) << "ctl was answered by a replica that is not its answerer";
  EXPECT_EQ(service_.steps.load(), 1) << "only nope reached the service";
  EXPECT_EQ(Dropped("other_replica"), 1);
  // The answering passes here: the same seq is solved now (no seq history
  // was kept of a controller answered elsewhere).
  {
    std::lock_guard<std::mutex> lock(service_.mutex);
    service_.answered_elsewhere.clear();
  }
  client_->SendState({"ctl", 1, {10.0}});
  std::optional<api::dds::ControlActionValues> action = client_->NextAction(5s);
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->controller_id, "ctl");
  EXPECT_EQ(action->seq, 1u);
  EXPECT_THAT(action->u, ::testing::ElementsAre(-5.0));
}

TEST_F(DdsAdapterTest, AnXOverTheIdlBoundCannotBeWritten) {
  // In one process Cyclone delivers without deserializing, so the bound is
  // seen at the writer (tests/drcd_dds_test.sh sends one from a peer whose
  // IDL has no bound).
  const api::dds::StateMeasurementValues oversized{"ctl", 1, api::Vector(drc_MAX_STATE_DIMENSION + 1, 1.0)};
  const drc_StateMeasurement sample = oversized.View();
  dds_entity_t participant = dds_create_participant(domain_, nullptr, nullptr);
  ASSERT_GT(participant, 0);
  dds_qos_t* qos = api::dds::CreateControlQos();
  StatusOr<api::dds::DrcTopics> topics = api::dds::CreateTopics(participant, qos);
  ASSERT_TRUE(topics.ok());
  const dds_entity_t writer = dds_create_writer(participant, topics->state, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(writer, 0);
  EXPECT_LT(dds_write(writer, &sample), 0);
  EXPECT_EQ(dds_delete(participant), DDS_RETCODE_OK);
  EXPECT_EQ(service_.steps.load(), 0);
}

TEST_F(DdsAdapterTest, ATighteningIsAnsweredAndABadOneNamesItsField) {
  api::TightenRequest request;
  request.constraint = api::ExpressionSpec{"x1 + xi1 - 3"};
  request.scenarios = {{0.1}, {0.2}};
  request.method.name = "gradient";
  request.method.epsilon = 0.25;
  request.points = {{1.0}, {2.0}};
  StatusOr<api::dds::TightenRequestValues> values = api::dds::EncodeTightenRequest(request, "tester", 11);
  ASSERT_TRUE(values.ok());
  client_->Send(*values);
  std::optional<api::dds::TightenReplyValues> reply = client_->NextReply(5s);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status, "ok");
  EXPECT_EQ(reply->request_id, 11u);
  EXPECT_EQ(reply->scenario_count, 2u);
  EXPECT_THAT(reply->robust_values, ::testing::ElementsAre(0.5, 0.5));

  values->request_id = 12;
  values->scenarios.push_back(0.3);
  values->uncertainty_dimension = 2;  // 3 numbers in rows of 2
  client_->Send(*values);
  std::optional<api::dds::TightenReplyValues> bad = client_->NextReply(5s);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->request_id, 12u);
  EXPECT_EQ(bad->status, "invalid_argument");
  EXPECT_EQ(bad->error_field, "/scenarios");
  EXPECT_EQ(service_.tightenings.load(), 1);
}

TEST(DdsAdapterOptionsTest, ValidateNamesTheValueOutOfRange) {
  EXPECT_TRUE(DdsAdapterOptions{}.Validate().ok());
  auto expect_invalid = [](const DdsAdapterOptions& options, const std::string& part) {
    const Status status = options.Validate();
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(status.field(), "/dds");
    EXPECT_THAT(status.message(), ::testing::HasSubstr(part));
  };
  DdsAdapterOptions options;
  options.domain_id = 231;
  expect_invalid(options, "domain id");
  options = DdsAdapterOptions{};
  options.deadline = 0ms;
  expect_invalid(options, "deadline");
  options = DdsAdapterOptions{};
  options.dispatchers = 0;
  expect_invalid(options, "dispatchers");
  options.dispatchers = 65;
  expect_invalid(options, "dispatchers");
  options = DdsAdapterOptions{};
  options.max_waiting_tightenings = 0;
  expect_invalid(options, "max_waiting_tightenings");
}

}  // namespace
}  // namespace drc::server_dds
