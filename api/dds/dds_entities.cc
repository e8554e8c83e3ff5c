#include "api/dds/dds_entities.h"

#include "api/dds/idl_codec.h"
#include "api/dds/ros2_codec.h"

namespace drc::api::dds {

dds_qos_t* CreateControlQos() {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  return qos;
}

Status DdsError(const std::string& what, dds_return_t rc) {
  return Status(StatusCode::kUnavailable, what + ": " + dds_strretcode(rc));
}

StatusOr<DdsNaming> ParseDdsNaming(const std::string& text, const std::string& field) {
  if (text == "dds") return DdsNaming::kDds;
  if (text == "ros2") return DdsNaming::kRos2;
  return Status::Invalid(field, "must be dds or ros2, got '" + text + "'");
}

const char* DdsNamingName(DdsNaming naming) { return naming == DdsNaming::kRos2 ? "ros2" : "dds"; }

DrcTopicNames TopicNamesOf(DdsNaming naming) {
  if (naming == DdsNaming::kRos2) {
    return {kRos2StateTopic, kRos2ControlTopic, kRos2TightenRequestTopic, kRos2TightenReplyTopic};
  }
  return {kStateTopic, kControlTopic, kTightenRequestTopic, kTightenReplyTopic};
}

dds_qos_t* CreateRos2Qos() {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, kRos2HistoryDepth);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_writer_data_lifecycle(qos, false);
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(qos, 1, xcdr1);
  return qos;
}

dds_qos_t* CreateQos(DdsNaming naming) { return naming == DdsNaming::kRos2 ? CreateRos2Qos() : CreateControlQos(); }

StatusOr<DrcTopics> CreateTopics(dds_entity_t participant, const dds_qos_t* qos, DdsNaming naming) {
  DrcTopics topics;
  const bool ros2 = naming == DdsNaming::kRos2;
  const DrcTopicNames names = TopicNamesOf(naming);
  const struct {
    dds_entity_t* topic;
    const dds_topic_descriptor_t* descriptor;
    const char* name;
  } specs[] = {
      {&topics.state, ros2 ? &drc_msg_dds__StateMeasurement__desc : &drc_StateMeasurement_desc, names.state},
      {&topics.control, ros2 ? &drc_msg_dds__ControlAction__desc : &drc_ControlAction_desc, names.control},
      {&topics.tighten_request, ros2 ? &drc_msg_dds__TightenRequest__desc : &drc_TightenRequest_desc,
       names.tighten_request},
      {&topics.tighten_reply, ros2 ? &drc_msg_dds__TightenReply__desc : &drc_TightenReply_desc, names.tighten_reply}};
  for (const auto& spec : specs) {
    *spec.topic = dds_create_topic(participant, spec.descriptor, spec.name, qos, nullptr);
    if (*spec.topic < 0) return DdsError(std::string("dds_create_topic ") + spec.name, *spec.topic);
  }
  return topics;
}

StatusOr<DrcEndpoints> CreateEndpoints(dds_entity_t participant, DrcSide side, DdsNaming naming) {
  dds_qos_t* qos = CreateQos(naming);
  StatusOr<DrcTopics> topics = CreateTopics(participant, qos, naming);
  if (!topics.ok()) {
    dds_delete_qos(qos);
    return topics.status();
  }
  const bool daemon = side == DrcSide::kDaemon;
  // A reader where this side takes samples, a writer where it sends them.
  auto endpoint = [&](dds_entity_t topic, bool reads) {
    return reads ? dds_create_reader(participant, topic, qos, nullptr) : dds_create_writer(participant, topic, qos, nullptr);
  };
  DrcEndpoints endpoints;
  endpoints.state = endpoint(topics->state, daemon);
  endpoints.control = endpoint(topics->control, !daemon);
  endpoints.tighten_request = endpoint(topics->tighten_request, daemon);
  endpoints.tighten_reply = endpoint(topics->tighten_reply, !daemon);
  dds_delete_qos(qos);
  for (dds_entity_t entity :
       {endpoints.state, endpoints.control, endpoints.tighten_request, endpoints.tighten_reply}) {
    if (entity < 0) return DdsError("dds_create_reader/writer", entity);
  }
  return endpoints;
}

std::string SampleSizeLimitXml() {
  return "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><Internal><MaxSampleSize>" +
         std::to_string(kMaxSampleBytes) + "B</MaxSampleSize></Internal></Domain></CycloneDDS>";
}

StatusOr<dds_entity_t> CreateConfiguredParticipant(std::uint32_t domain_id, const std::string& config,
                                                   dds_entity_t* domain) {
  // Cyclone reads the sources in order and a later setting wins, so a
  // configuration of the user's may raise or lower the limit.
  const std::string effective = SampleSizeLimitXml() + "," + (config.empty() ? std::string(LoopbackConfigXml()) : config);
  const dds_entity_t created = dds_create_domain(domain_id, effective.c_str());
  if (created < 0) return DdsError("dds_create_domain " + std::to_string(domain_id), created);
  const dds_entity_t participant = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant < 0) {
    (void)dds_delete(created);  // the participant's failure is the one reported
    return DdsError("dds_create_participant", participant);
  }
  *domain = created;
  return participant;
}

}  // namespace drc::api::dds
