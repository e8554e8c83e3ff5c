#pragma once

// What drcd and every DDS client agree on besides the types: the QoS of the
// four topics and how a participant is pinned to a configuration. In
// api/dds so that both sides use one definition.

#include <cstdint>
#include <string>

#include <dds/dds.h>

#include "common/status.h"

namespace drc::api::dds {

/// The QoS of drc_state, drc_control and the tightening pair, for topics,
/// readers and writers alike, chosen for control: reliable (a lost sample
/// is repeated, max blocking 1 s), keep-last 1 per instance (a newer
/// measurement of a controller replaces an older one not yet taken: only the
/// latest state matters), volatile (a late joiner gets no stale states).
/// The caller owns the result (dds_delete_qos).
dds_qos_t* CreateControlQos();

/// A Status for a failed Cyclone call: "what: dds_strretcode(rc)".
Status DdsError(const std::string& what, dds_return_t rc);

/// drcd's four topics, in one participant.
struct DrcTopics {
  dds_entity_t state = 0;            ///< drc_state, StateMeasurement
  dds_entity_t control = 0;          ///< drc_control, ControlAction
  dds_entity_t tighten_request = 0;  ///< drc_tighten_request, TightenRequest
  dds_entity_t tighten_reply = 0;    ///< drc_tighten_reply, TightenReply
};

/// Creates (or finds) the four topics in `participant` with `qos`
/// (CreateControlQos()); the participant owns them. kUnavailable naming the
/// topic on failure.
StatusOr<DrcTopics> CreateTopics(dds_entity_t participant, const dds_qos_t* qos);

/// Which end of the drc topics a participant is: the daemon reads states and
/// tightening requests and writes controls and replies; a plant the reverse.
enum class DrcSide { kDaemon, kPlant };

/// One participant's reader or writer of each of the four topics, by its
/// side: for kDaemon `state` and `tighten_request` are readers and `control`
/// and `tighten_reply` writers; for kPlant the other way round.
struct DrcEndpoints {
  dds_entity_t state = 0;            ///< drc_state
  dds_entity_t control = 0;          ///< drc_control
  dds_entity_t tighten_request = 0;  ///< drc_tighten_request
  dds_entity_t tighten_reply = 0;    ///< drc_tighten_reply
};

/// Creates the topics (CreateTopics) and `side`'s four readers and writers
/// in `participant`, all with CreateControlQos() (drcd and every client must
/// use the same QoS: a mismatch leaves reader and writer unmatched without
/// an error). The participant owns them. kUnavailable naming the failed call.
StatusOr<DrcEndpoints> CreateEndpoints(dds_entity_t participant, DrcSide side);

/// The largest sample (its CDR form) a drc participant sends or accepts:
/// above the largest one api/drc.idl's bounds allow (a TightenRequest with
/// 4 MiB of scenarios and 512 KiB of points), far below what would let one
/// sample make a process hold hundreds of MB.
inline constexpr std::uint32_t kMaxSampleBytes = std::uint32_t{8} << 20;

/// The Cyclone configuration that sets Internal/MaxSampleSize to
/// kMaxSampleBytes: Cyclone then drops a larger sample at its first
/// fragment, before reassembling it (and fails a dds_write of one).
std::string SampleSizeLimitXml();

/// Creates domain `domain_id` with SampleSizeLimitXml() followed by `config`
/// (XML or file:// URIs as in CYCLONEDDS_URI, which may set its own
/// MaxSampleSize; empty means LoopbackConfigXml()) and a participant in it.
/// Returns the participant; dds_delete on it, then on the domain
/// (`*domain`), releases both. kUnavailable with Cyclone's reason on failure.
StatusOr<dds_entity_t> CreateConfiguredParticipant(std::uint32_t domain_id, const std::string& config,
                                                   dds_entity_t* domain);

}  // namespace drc::api::dds
