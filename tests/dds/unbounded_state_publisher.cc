// A DDS peer for tests/drcd_dds_test.sh: publishes one StateMeasurement
// with an x of COUNT numbers on drc_state, from a type without api/drc.idl's
// bounds (unbounded_state_measurement.idl), so that drcd receives what its own
// clients could not send. Joins the domain with the configuration in
// CYCLONEDDS_URI (the test pins it to loopback) and no sample size limit.
//
//   unbounded_state_publisher DOMAIN CONTROLLER_ID SEQ COUNT
//
// Exit status 0 once drcd's reader acknowledged the sample (it was
// delivered to drcd's process, whatever drcd then did with it), 1 on any
// failed Cyclone call, 2 on bad arguments.

#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "unbounded_state_measurement.h"

namespace {

int Failed(const char* what, dds_return_t rc) {
  std::cerr << "unbounded_state_publisher: " << what << ": " << dds_strretcode(rc) << "\n";
  return 1;
}

// Writes the sample and waits for its acknowledgement; the participant is
// deleted by the caller whatever this returns.
int Publish(dds_entity_t participant, const char* controller_id, std::uint64_t seq, std::uint32_t count) {
  // The QoS of api/dds/dds_entities.h's CreateControlQos, restated: this
  // peer does not link drcd's libraries.
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  const dds_entity_t topic = dds_create_topic(participant, &drc_StateMeasurement_desc, "drc_state", qos, nullptr);
  const dds_entity_t writer = topic < 0 ? topic : dds_create_writer(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (topic < 0) return Failed("dds_create_topic", topic);
  if (writer < 0) return Failed("dds_create_writer", writer);
  for (int waited_ms = 0;; waited_ms += 10) {
    dds_publication_matched_status_t matched{};
    const dds_return_t rc = dds_get_publication_matched_status(writer, &matched);
    if (rc < 0) return Failed("dds_get_publication_matched_status", rc);
    if (matched.current_count > 0) break;
    if (waited_ms >= 30000) return Failed("no reader of drc_state within 30 s", DDS_RETCODE_TIMEOUT);
    dds_sleepfor(DDS_MSECS(10));
  }
  std::vector<double> x(count, 1.0);
  drc_StateMeasurement sample{};
  sample.controller_id = const_cast<char*>(controller_id);
  sample.seq = seq;
  sample.x._maximum = sample.x._length = count;
  sample.x._buffer = x.data();
  sample.x._release = false;
  if (const dds_return_t rc = dds_write(writer, &sample); rc < 0) return Failed("dds_write", rc);
  if (const dds_return_t rc = dds_wait_for_acks(writer, DDS_SECS(30)); rc < 0) return Failed("dds_wait_for_acks", rc);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: unbounded_state_publisher DOMAIN CONTROLLER_ID SEQ COUNT\n";
    return 2;
  }
  const unsigned long domain = std::strtoul(argv[1], nullptr, 10);
  const unsigned long long seq = std::strtoull(argv[3], nullptr, 10);
  const unsigned long count = std::strtoul(argv[4], nullptr, 10);
  if (domain > 230 || count > (1ul << 28)) {
    std::cerr << "unbounded_state_publisher: DOMAIN must be 0..230 and COUNT at most 2^28\n";
    return 2;
  }
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (participant < 0) return Failed("dds_create_participant", participant);
  const int status = Publish(participant, argv[2], seq, static_cast<std::uint32_t>(count));
  if (const dds_return_t rc = dds_delete(participant); rc < 0 && status == 0) return Failed("dds_delete", rc);
  return status;
}
