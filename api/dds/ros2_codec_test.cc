#include "api/dds/ros2_codec.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/dds/dds_entities.h"

namespace drc::api::dds {
namespace {

using ::testing::ElementsAre;

// ---- the codec: model -> values -> ROS 2 sample -> values -> model ----------

TEST(Ros2CodecTest, StateMeasurementRoundTripsToTheSameStepRequest) {
  const StateMeasurementValues sent{"ctrl-1", 17, {1.5, -2.25, 0.0}};
  const drc_msg_dds__StateMeasurement_ sample = Ros2View(sent);
  EXPECT_STREQ(sample.controller_id, "ctrl-1");
  EXPECT_EQ(sample.seq, 17u);
  ASSERT_EQ(sample.x._length, 3u);
  StatusOr<StateMeasurementValues> back = DecodeRos2StateMeasurement(sample);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->controller_id, "ctrl-1");
  EXPECT_EQ(back->seq, 17u);
  EXPECT_THAT(ToStepRequest(*back).x, ElementsAre(1.5, -2.25, 0.0));
}

TEST(Ros2CodecTest, AMeasurementIsCheckedAsOverApiDrcIdl) {
  const StateMeasurementValues not_finite{"ctrl-1", 1, {1.0, std::numeric_limits<double>::quiet_NaN()}};
  StatusOr<StateMeasurementValues> decoded = DecodeRos2StateMeasurement(Ros2View(not_finite));
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().field(), "/x/1");
  const StateMeasurementValues no_id{"", 1, {1.0}};
  decoded = DecodeRos2StateMeasurement(Ros2View(no_id));
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().field(), "/controller_id");
}

TEST(Ros2CodecTest, ControlActionRoundTripsEveryField) {
  StepResponse step;
  step.step = 4;
  step.u = {0.25, -1.0};
  step.v = {0.5, 0.125};
  step.status = "optimal";
  step.fallback = true;
  step.solve_time_ms = 3.5;
  step.iterations = 12;
  step.solver = "sqp";
  step.kkt_residual = 1e-9;
  step.adaptation = AdaptationReportModel{{0.1, 0.2, 0.3}, 0.05, 0, "mixed", 20};
  const ControlActionValues sent = EncodeControlAction("ctrl-2", 99, step);
  const ControlActionValues back = DecodeRos2ControlAction(Ros2View(sent));
  EXPECT_EQ(back.controller_id, "ctrl-2");
  EXPECT_EQ(back.seq, 99u);
  EXPECT_THAT(back.u, ElementsAre(0.25, -1.0));
  EXPECT_THAT(back.v, ElementsAre(0.5, 0.125));
  EXPECT_EQ(back.status, "optimal");
  EXPECT_EQ(back.step, 4u);
  EXPECT_TRUE(back.fallback);
  EXPECT_EQ(back.solve_time_ms, 3.5);
  EXPECT_EQ(back.iterations, 12u);
  EXPECT_EQ(back.solver, "sqp");
  EXPECT_EQ(back.kkt_residual, 1e-9);
  EXPECT_EQ(back.scenario_source, "mixed");
  EXPECT_THAT(back.adaptation_radius, ElementsAre(0.1, 0.2, 0.3));
  EXPECT_EQ(back.adaptation_shift, 0.05);
  EXPECT_EQ(back.adaptation_window, 20u);
  EXPECT_TRUE(back.error_message.empty());
}

TEST(Ros2CodecTest, AFailedStepTravelsAsItsStatus) {
  const ControlActionValues sent =
      EncodeControlAction("nope", 3, Status(StatusCode::kNotFound, "no controller nope"));
  const ControlActionValues back = DecodeRos2ControlAction(Ros2View(sent));
  EXPECT_EQ(back.status, "unknown_controller");
  EXPECT_EQ(back.error_message, "no controller nope");
  EXPECT_TRUE(back.u.empty());
}

TEST(Ros2CodecTest, TightenRequestRoundTripsToTheSameModelRequest) {
  TightenRequest request;
  request.constraint = LinearSpec{{1.0, -2.0}, {0.5, 0.25}, 3.5};
  request.scenarios = {{0.1, 0.2}, {-0.3, 0.4}, {0.5, -0.6}};
  request.method.name = "kernel";
  request.method.epsilon = 0.25;
  request.method.bandwidth = 0.7;
  request.method.grid = GridSpec{5, 0.0};
  request.points = {{10, 2}, {1, -1}};
  StatusOr<TightenRequestValues> values = EncodeTightenRequest(request, "client-7", 42);
  ASSERT_TRUE(values.ok()) << values.status().ToString();
  const TightenRequestValues copied = CopyRos2TightenRequest(Ros2View(*values));
  EXPECT_EQ(copied.client_id, "client-7");
  EXPECT_EQ(copied.request_id, 42u);
  StatusOr<TightenRequest> back = DecodeTightenRequest(copied);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  const auto& linear = std::get<LinearSpec>(back->constraint);
  EXPECT_THAT(linear.a, ElementsAre(1.0, -2.0));
  EXPECT_THAT(linear.g, ElementsAre(0.5, 0.25));
  EXPECT_EQ(linear.b, 3.5);
  EXPECT_EQ(back->scenarios, request.scenarios);
  EXPECT_EQ(back->points, request.points);
  EXPECT_EQ(back->method.name, "kernel");
  EXPECT_EQ(back->method.epsilon, 0.25);
  EXPECT_EQ(back->method.bandwidth, 0.7);
  EXPECT_EQ(back->method.grid.points_per_dim, 5);
  EXPECT_EQ(back->method.grid.margin, 0.0);
}

TEST(Ros2CodecTest, TightenReplyRoundTripsEveryField) {
  TightenResponse response;
  response.epsilon = 0.1;
  response.scenario_count = 22;
  response.linear = LinearTightening{{1.0, 2.0}, 2.662922, std::nullopt};
  TightenPoint first;
  first.scenario_value = -1.0;
  first.regularizer = 0.5;
  first.robust_value = -0.5;
  first.satisfied = true;
  TightenPoint second;
  second.scenario_value = 1.0;
  second.regularizer = 0.25;
  second.robust_value = 1.25;
  second.satisfied = false;
  response.points = {first, second};
  TightenReplyValues sent = EncodeTightenReply("client-7", 42, response);
  const TightenReplyValues back = DecodeRos2TightenReply(Ros2View(sent));
  EXPECT_EQ(back.client_id, "client-7");
  EXPECT_EQ(back.request_id, 42u);
  EXPECT_EQ(back.status, "ok");
  EXPECT_EQ(back.epsilon, 0.1);
  EXPECT_EQ(back.scenario_count, 22u);
  EXPECT_THAT(back.scenario_values, ElementsAre(-1.0, 1.0));
  EXPECT_THAT(back.regularizers, ElementsAre(0.5, 0.25));
  EXPECT_THAT(back.robust_values, ElementsAre(-0.5, 1.25));
  EXPECT_THAT(back.satisfied, ElementsAre(true, false));
  EXPECT_TRUE(back.has_linear);
  EXPECT_EQ(back.b_tightened, 2.662922);
}

// ---- the names a ROS 2 peer looks for ----------------------------------------

TEST(Ros2CodecTest, TheTypesAreRegisteredUnderRmwCycloneddsNames) {
  EXPECT_STREQ(drc_msg_dds__StateMeasurement__desc.m_typename, kRos2StateType);
  EXPECT_STREQ(drc_msg_dds__ControlAction__desc.m_typename, kRos2ControlType);
  EXPECT_STREQ(drc_msg_dds__TightenRequest__desc.m_typename, kRos2TightenRequestType);
  EXPECT_STREQ(drc_msg_dds__TightenReply__desc.m_typename, kRos2TightenReplyType);
  // No keys: a .msg has none, and rmw_cyclonedds registers every type keyless.
  EXPECT_EQ(drc_msg_dds__StateMeasurement__desc.m_nkeys, 0u);
  EXPECT_EQ(drc_msg_dds__ControlAction__desc.m_nkeys, 0u);
  EXPECT_EQ(drc_msg_dds__TightenRequest__desc.m_nkeys, 0u);
  EXPECT_EQ(drc_msg_dds__TightenReply__desc.m_nkeys, 0u);
  const DrcTopicNames names = TopicNamesOf(DdsNaming::kRos2);
  EXPECT_STREQ(names.state, "rt/drc_state");
  EXPECT_STREQ(names.control, "rt/drc_control");
  EXPECT_STREQ(names.tighten_request, "rt/drc_tighten_request");
  EXPECT_STREQ(names.tighten_reply, "rt/drc_tighten_reply");
  EXPECT_STREQ(TopicNamesOf(DdsNaming::kDds).state, "drc_state");
}

TEST(Ros2CodecTest, NamingParsesDdsAndRos2Only) {
  EXPECT_EQ(*ParseDdsNaming("dds", "--dds-naming"), DdsNaming::kDds);
  EXPECT_EQ(*ParseDdsNaming("ros2", "--dds-naming"), DdsNaming::kRos2);
  StatusOr<DdsNaming> bad = ParseDdsNaming("ROS2", "--dds-naming");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "--dds-naming");
  EXPECT_STREQ(DdsNamingName(DdsNaming::kRos2), "ros2");
}

// ---- through Cyclone: serialized as XCDR1 and back -----------------------------

class Ros2EndpointsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    StatusOr<dds_entity_t> participant =
        // 100..149, as the other unit tests; the shell tests use 10..99 and
        // 150..229. The ids written below carry this process's pid.
        CreateConfiguredParticipant(100 + static_cast<std::uint32_t>(getpid() % 50), "", &domain_);
    ASSERT_TRUE(participant.ok()) << participant.status().ToString();
    participant_ = *participant;
  }
  void TearDown() override {
    if (participant_ > 0) dds_delete(participant_);
    if (domain_ > 0) dds_delete(domain_);
  }
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
};

std::string NameOf(dds_entity_t topic, bool type) {
  char name[256] = {};
  const dds_return_t rc = type ? dds_get_type_name(topic, name, sizeof name) : dds_get_name(topic, name, sizeof name);
  return rc < 0 ? std::string("error: ") + dds_strretcode(rc) : std::string(name);
}

TEST_F(Ros2EndpointsTest, TheTopicsCarryRos2NamesAndXcdr1) {
  StatusOr<DrcEndpoints> daemon = CreateEndpoints(participant_, DrcSide::kDaemon, DdsNaming::kRos2);
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  const dds_entity_t state_topic = dds_get_topic(daemon->state);
  const dds_entity_t control_topic = dds_get_topic(daemon->control);
  ASSERT_GT(state_topic, 0);
  ASSERT_GT(control_topic, 0);
  EXPECT_EQ(NameOf(state_topic, false), "rt/drc_state");
  EXPECT_EQ(NameOf(state_topic, true), "drc::msg::dds_::StateMeasurement_");
  EXPECT_EQ(NameOf(control_topic, false), "rt/drc_control");
  EXPECT_EQ(NameOf(control_topic, true), "drc::msg::dds_::ControlAction_");
  EXPECT_EQ(NameOf(dds_get_topic(daemon->tighten_request), true), "drc::msg::dds_::TightenRequest_");
  EXPECT_EQ(NameOf(dds_get_topic(daemon->tighten_reply), false), "rt/drc_tighten_reply");
  for (dds_entity_t entity : {daemon->state, daemon->control, daemon->tighten_request, daemon->tighten_reply}) {
    dds_qos_t* qos = dds_create_qos();
    ASSERT_EQ(dds_get_qos(entity, qos), DDS_RETCODE_OK);
    uint32_t count = 0;
    dds_data_representation_id_t* ids = nullptr;
    ASSERT_TRUE(dds_qget_data_representation(qos, &count, &ids));
    ASSERT_EQ(count, 1u);
    EXPECT_EQ(ids[0], DDS_DATA_REPRESENTATION_XCDR1);
    dds_history_kind_t history;
    int32_t depth = 0;
    ASSERT_TRUE(dds_qget_history(qos, &history, &depth));
    EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
    EXPECT_EQ(depth, kRos2HistoryDepth);
    dds_reliability_kind_t reliability;
    dds_duration_t blocking = 0;
    ASSERT_TRUE(dds_qget_reliability(qos, &reliability, &blocking));
    EXPECT_EQ(reliability, DDS_RELIABILITY_RELIABLE);
    dds_durability_kind_t durability;
    ASSERT_TRUE(dds_qget_durability(qos, &durability));
    EXPECT_EQ(durability, DDS_DURABILITY_VOLATILE);
    dds_free(ids);
    dds_delete_qos(qos);
  }
}

TEST_F(Ros2EndpointsTest, MeasurementsOfManyControllersAllArriveThroughOneInstance) {
  StatusOr<DrcEndpoints> daemon = CreateEndpoints(participant_, DrcSide::kDaemon, DdsNaming::kRos2);
  StatusOr<DrcEndpoints> plant = CreateEndpoints(participant_, DrcSide::kPlant, DdsNaming::kRos2);
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  ASSERT_TRUE(plant.ok()) << plant.status().ToString();
  // 40 controllers' measurements before the daemon takes any: keyless, so one
  // instance; the depth keeps them all (keep-last 1 would keep one).
  constexpr int kControllers = 40;
  const std::string prefix = "ctrl-" + std::to_string(getpid()) + "-";
  for (int i = 0; i < kControllers; ++i) {
    const StateMeasurementValues measurement{prefix + std::to_string(i), static_cast<std::uint64_t>(i),
                                             {0.5 * i, -1.0}};
    const drc_msg_dds__StateMeasurement_ sample = Ros2View(measurement);
    ASSERT_EQ(dds_write(plant->state, &sample), DDS_RETCODE_OK);
  }
  std::map<std::string, StateMeasurementValues> received;
  for (int attempt = 0; attempt < 200 && static_cast<int>(received.size()) < kControllers; ++attempt) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const dds_return_t taken = dds_take(daemon->state, samples, infos, 64, 64);
    ASSERT_GE(taken, 0) << dds_strretcode(taken);
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;
      StatusOr<StateMeasurementValues> decoded =
          DecodeRos2StateMeasurement(*static_cast<const drc_msg_dds__StateMeasurement_*>(samples[i]));
      ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
      if (decoded->controller_id.rfind(prefix, 0) == 0) received[decoded->controller_id] = *decoded;
    }
    if (taken > 0) {
      ASSERT_EQ(dds_return_loan(daemon->state, samples, taken), DDS_RETCODE_OK);
    }
    if (taken == 0) dds_sleepfor(DDS_MSECS(10));
  }
  ASSERT_EQ(received.size(), static_cast<size_t>(kControllers));
  EXPECT_EQ(received[prefix + "7"].seq, 7u);
  EXPECT_THAT(received[prefix + "7"].x, ElementsAre(3.5, -1.0));
}

// ---- the .msg files are the IDL ----------------------------------------------

// The members of struct `name` in an IDL file, as "type name" strings.
std::vector<std::string> IdlMembers(const std::string& idl, const std::string& name) {
  const size_t start = idl.find("struct " + name + " {");
  if (start == std::string::npos) return {"struct " + name + " missing"};
  const size_t end = idl.find("};", start);
  std::istringstream body(idl.substr(start, end - start));
  std::vector<std::string> members;
  std::string line;
  std::getline(body, line);  // the struct line
  const std::regex member(R"(^\s*(.+?)\s+([a-z_][a-z0-9_]*);\s*$)");
  while (std::getline(body, line)) {
    if (const size_t comment = line.find("//"); comment != std::string::npos) line.erase(comment);
    std::smatch match;
    if (std::regex_match(line, match, member)) members.push_back(match[1].str() + " " + match[2].str());
  }
  return members;
}

// What rosidl makes of a .msg file's fields: the IDL type of each (rosidl's
// mapping for the types drc uses) and its name, which must be lower_snake_case.
std::vector<std::string> MsgMembersAsIdl(const std::string& msg) {
  const std::map<std::string, std::string> idl_of = {{"string", "string"}, {"uint64", "uint64"}, {"uint32", "uint32"},
                                                      {"float64", "double"}, {"bool", "boolean"}};
  const std::regex field(R"(^([a-z0-9]+)(\[<=([0-9]+)\])?\s+([a-z][a-z0-9_]*)\s*(#.*)?$)");
  std::istringstream lines(msg);
  std::vector<std::string> members;
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::smatch match;
    if (!std::regex_match(line, match, field) || idl_of.count(match[1].str()) == 0) {
      members.push_back("unexpected line: " + line);
      continue;
    }
    const std::string type = idl_of.at(match[1].str());
    members.push_back((match[2].matched ? "sequence<" + type + ", " + match[3].str() + ">" : type) + " " +
                      match[4].str());
  }
  return members;
}

std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

TEST(Ros2PackageTest, EachMsgFileIsItsStructInDrcRos2Idl) {
  const std::string idl = ReadFile(std::string(DRC_SOURCE_DIR) + "/api/dds/ros2/drc_ros2.idl");
  ASSERT_FALSE(idl.empty());
  for (const char* message : {"StateMeasurement", "ControlAction", "TightenRequest", "TightenReply"}) {
    const std::string msg = ReadFile(std::string(DRC_SOURCE_DIR) + "/clients/ros2/drc/msg/" + message + ".msg");
    ASSERT_FALSE(msg.empty()) << message;
    EXPECT_EQ(MsgMembersAsIdl(msg), IdlMembers(idl, std::string(message) + "_")) << message;
  }
  // And the same field names, in the same order, as api/drc.idl (whose
  // types add @key and name their bounds).
  const std::string drc_idl = ReadFile(std::string(DRC_SOURCE_DIR) + "/api/drc.idl");
  auto names = [](const std::vector<std::string>& members) {
    std::vector<std::string> result;
    for (const std::string& member : members) result.push_back(member.substr(member.rfind(' ') + 1));
    return result;
  };
  for (const std::string message : {"StateMeasurement", "ControlAction", "TightenRequest", "TightenReply"}) {
    const std::vector<std::string> drc_names = names(IdlMembers(drc_idl, message));
    EXPECT_GE(drc_names.size(), 3u) << message;
    EXPECT_EQ(drc_names, names(IdlMembers(idl, message + "_"))) << message;
  }
}

}  // namespace
}  // namespace drc::api::dds
