#include "api/dds/dds_entities.h"

#include "api/dds/idl_codec.h"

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

StatusOr<DrcTopics> CreateTopics(dds_entity_t participant, const dds_qos_t* qos) {
  DrcTopics topics;
  const struct {
    dds_entity_t* topic;
    const dds_topic_descriptor_t* descriptor;
    const char* name;
  } specs[] = {{&topics.state, &drc_StateMeasurement_desc, kStateTopic},
               {&topics.control, &drc_ControlAction_desc, kControlTopic},
               {&topics.tighten_request, &drc_TightenRequest_desc, kTightenRequestTopic},
               {&topics.tighten_reply, &drc_TightenReply_desc, kTightenReplyTopic}};
  for (const auto& spec : specs) {
    *spec.topic = dds_create_topic(participant, spec.descriptor, spec.name, qos, nullptr);
    if (*spec.topic < 0) return DdsError(std::string("dds_create_topic ") + spec.name, *spec.topic);
  }
  return topics;
}

StatusOr<DrcEndpoints> CreateEndpoints(dds_entity_t participant, DrcSide side) {
  dds_qos_t* qos = CreateControlQos();
  StatusOr<DrcTopics> topics = CreateTopics(participant, qos);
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
