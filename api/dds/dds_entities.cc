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

StatusOr<dds_entity_t> CreateConfiguredParticipant(std::uint32_t domain_id, const std::string& config,
                                                   dds_entity_t* domain) {
  const std::string effective = config.empty() ? std::string(LoopbackConfigXml()) : config;
  const dds_entity_t created = dds_create_domain(domain_id, effective.c_str());
  if (created < 0) return DdsError("dds_create_domain " + std::to_string(domain_id), created);
  const dds_entity_t participant = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant < 0) {
    dds_delete(created);
    return DdsError("dds_create_participant", participant);
  }
  *domain = created;
  return participant;
}

}  // namespace drc::api::dds
