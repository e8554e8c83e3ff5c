// The endpoint under DdsNaming::kRos2: the same admission and answers as
// under api/drc.idl's names (dds_adapter_test.cc), over ROS 2's topics and
// keyless types, where every controller shares one instance.

#include <unistd.h>

#include <atomic>
#include <limits>
#include <map>
#include <optional>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/dds/dds_entities.h"
#include "api/dds/ros2_codec.h"
#include "server/dds/dds_adapter.h"

namespace drc::server_dds {
namespace {

using namespace std::chrono_literals;

// u = -0.5 x_0 for controllers named "ctl-*"; no other controller;
// a tightening answers robust_value = 2 * epsilon.
class ScriptedService : public DdsService {
 public:
  StatusOr<bool> Answers(const std::string&) override { return true; }
  StatusOr<api::StepResponse> Step(const std::string& controller_id, const api::StepRequest& request,
                                   std::chrono::steady_clock::time_point) override {
    ++steps;
    if (controller_id.rfind("ctl-", 0) != 0) return Status(StatusCode::kNotFound, "no controller " + controller_id);
    api::StepResponse response;
    response.u = {-0.5 * request.x[0]};
    response.status = "optimal";
    response.solver = "sqp";
    return response;
  }
  StatusOr<api::TightenResponse> Tighten(const api::TightenRequest& request,
                                         std::chrono::steady_clock::time_point) override {
    api::TightenResponse response;
    response.epsilon = request.method.epsilon;
    response.scenario_count = static_cast<int>(request.scenarios.size());
    for (size_t i = 0; i < request.points.size(); ++i) {
      api::TightenPoint point;
      point.robust_value = 2 * request.method.epsilon;
      response.points.push_back(point);
    }
    return response;
  }
  std::atomic<int> steps{0};
};

class DdsAdapterRos2Test : public ::testing::Test {
 protected:
  void SetUp() override {
    DdsAdapterOptions options;
    // 100..149 as dds_adapter_test.cc (the shell tests use 10..99, 150..229);
    // other processes there use other topic names or other ids.
    options.domain_id = 100 + static_cast<std::uint32_t>(getpid() % 50);
    options.naming = api::dds::DdsNaming::kRos2;
    options.dispatchers = 2;
    StatusOr<std::unique_ptr<DdsAdapter>> adapter = DdsAdapter::Start(options, service_);
    ASSERT_TRUE(adapter.ok()) << adapter.status().ToString();
    adapter_ = std::move(*adapter);
    participant_ = dds_create_participant(options.domain_id, nullptr, nullptr);
    ASSERT_GT(participant_, 0) << dds_strretcode(participant_);
    StatusOr<api::dds::DrcEndpoints> plant =
        api::dds::CreateEndpoints(participant_, api::dds::DrcSide::kPlant, api::dds::DdsNaming::kRos2);
    ASSERT_TRUE(plant.ok()) << plant.status().ToString();
    plant_ = *plant;
    for (int i = 0; i < 500 && adapter_->Describe().state_publishers == 0; ++i) std::this_thread::sleep_for(10ms);
    ASSERT_GT(adapter_->Describe().state_publishers, 0);
    for (int i = 0; i < 500 && adapter_->Describe().control_subscribers == 0; ++i) std::this_thread::sleep_for(10ms);
    ASSERT_GT(adapter_->Describe().control_subscribers, 0);
  }
  void TearDown() override {
    if (participant_ > 0) {
      EXPECT_EQ(dds_delete(participant_), DDS_RETCODE_OK);
    }
    if (adapter_) adapter_->Stop();
  }

  // The control actions received within `within` whose id starts with
  // `prefix`, by controller id (the last one of each).
  std::map<std::string, api::dds::ControlActionValues> Actions(const std::string& prefix, size_t count,
                                                               std::chrono::milliseconds within) {
    std::map<std::string, api::dds::ControlActionValues> actions;
    const auto until = std::chrono::steady_clock::now() + within;
    while (actions.size() < count && std::chrono::steady_clock::now() < until) {
      void* samples[16] = {};
      dds_sample_info_t infos[16];
      const dds_return_t taken = dds_take(plant_.control, samples, infos, 16, 16);
      EXPECT_GE(taken, 0) << dds_strretcode(taken);
      if (taken <= 0) {
        std::this_thread::sleep_for(2ms);
        continue;
      }
      for (int i = 0; i < taken; ++i) {
        if (!infos[i].valid_data) continue;
        api::dds::ControlActionValues action =
            api::dds::DecodeRos2ControlAction(*static_cast<const drc_msg_dds__ControlAction_*>(samples[i]));
        if (action.controller_id.rfind(prefix, 0) == 0) actions[action.controller_id] = action;
      }
      EXPECT_EQ(dds_return_loan(plant_.control, samples, taken), DDS_RETCODE_OK);
    }
    return actions;
  }

  ScriptedService service_;
  std::unique_ptr<DdsAdapter> adapter_;
  dds_entity_t participant_ = 0;
  api::dds::DrcEndpoints plant_;
};

TEST_F(DdsAdapterRos2Test, EveryControllerOfABurstIsAnsweredThroughTheOneInstance) {
  // 30 controllers at once: keyless, all in one instance; with keep-last 1
  // (api/drc.idl's QoS) all but the last could be replaced unseen.
  const std::string prefix = "ctl-" + std::to_string(getpid()) + "-";
  constexpr int kControllers = 30;
  for (int i = 0; i < kControllers; ++i) {
    const api::dds::StateMeasurementValues measurement{prefix + std::to_string(i), 1, {2.0 * i, 0.0}};
    const drc_msg_dds__StateMeasurement_ sample = api::dds::Ros2View(measurement);
    ASSERT_EQ(dds_write(plant_.state, &sample), DDS_RETCODE_OK);
  }
  const std::map<std::string, api::dds::ControlActionValues> actions = Actions(prefix, kControllers, 20s);
  ASSERT_EQ(actions.size(), static_cast<size_t>(kControllers));
  for (int i = 0; i < kControllers; ++i) {
    const api::dds::ControlActionValues& action = actions.at(prefix + std::to_string(i));
    EXPECT_EQ(action.seq, 1u);
    EXPECT_EQ(action.status, "optimal");
    EXPECT_THAT(action.u, ::testing::ElementsAre(-1.0 * i));
  }
}

TEST_F(DdsAdapterRos2Test, AnUnknownControllerAndBadDataAreAnsweredAsUnderDdsNaming) {
  const std::string prefix = "nope-" + std::to_string(getpid()) + "-";
  const api::dds::StateMeasurementValues unknown{prefix + "a", 1, {1.0}};
  const api::dds::StateMeasurementValues bad{prefix + "b", 1, {1.0, std::numeric_limits<double>::infinity()}};
  for (const auto* measurement : {&unknown, &bad}) {
    const drc_msg_dds__StateMeasurement_ sample = api::dds::Ros2View(*measurement);
    ASSERT_EQ(dds_write(plant_.state, &sample), DDS_RETCODE_OK);
  }
  const std::map<std::string, api::dds::ControlActionValues> actions = Actions(prefix, 2, 10s);
  ASSERT_EQ(actions.size(), 2u);
  EXPECT_EQ(actions.at(prefix + "a").status, "unknown_controller");
  EXPECT_EQ(actions.at(prefix + "b").status, "invalid_argument");
  EXPECT_EQ(actions.at(prefix + "b").error_field, "/x/1");
}

TEST_F(DdsAdapterRos2Test, ATighteningIsAnsweredOnTheRos2ReplyTopic) {
  api::TightenRequest request;
  request.constraint = api::LinearSpec{{1.0, 0.0}, {}, 1.0};
  request.scenarios = {{0.1, 0.2}};
  request.method.name = "gradient";
  request.method.epsilon = 0.3;
  request.points = {{1.0, 2.0}, {0.0, 0.0}};
  const std::string client = "client-" + std::to_string(getpid());
  StatusOr<api::dds::TightenRequestValues> values = api::dds::EncodeTightenRequest(request, client, 5);
  ASSERT_TRUE(values.ok()) << values.status().ToString();
  const drc_msg_dds__TightenRequest_ sample = api::dds::Ros2View(*values);
  ASSERT_EQ(dds_write(plant_.tighten_request, &sample), DDS_RETCODE_OK);
  std::optional<api::dds::TightenReplyValues> reply;
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (!reply && std::chrono::steady_clock::now() < until) {
    void* samples[4] = {};
    dds_sample_info_t infos[4];
    const dds_return_t taken = dds_take(plant_.tighten_reply, samples, infos, 4, 4);
    ASSERT_GE(taken, 0) << dds_strretcode(taken);
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;
      api::dds::TightenReplyValues candidate =
          api::dds::DecodeRos2TightenReply(*static_cast<const drc_msg_dds__TightenReply_*>(samples[i]));
      if (candidate.client_id == client && candidate.request_id == 5) reply.emplace(std::move(candidate));
    }
    if (taken > 0) {
      ASSERT_EQ(dds_return_loan(plant_.tighten_reply, samples, taken), DDS_RETCODE_OK);
    } else {
      std::this_thread::sleep_for(2ms);
    }
  }
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status, "ok");
  EXPECT_THAT(reply->robust_values, ::testing::ElementsAre(0.6, 0.6));
  EXPECT_EQ(reply->scenario_count, 1u);
}

}  // namespace
}  // namespace drc::server_dds
