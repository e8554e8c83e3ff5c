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

/// The names (and types) drc's four topics go by (--dds-naming).
enum class DdsNaming {
  /// drc_state, drc_control, drc_tighten_request, drc_tighten_reply with
  /// api/drc.idl's keyed, appendable types (drc::StateMeasurement ...).
  kDds,
  /// ROS 2's: rt/drc_state ... with api/dds/ros2/drc_ros2.idl's final,
  /// keyless types (drc::msg::dds_::StateMeasurement_ ...): what a ROS 2
  /// node with rmw_cyclonedds publishes and subscribes to (ros2_codec.h).
  kRos2,
};

/// "dds" | "ros2" to a naming; kInvalidArgument at `field` otherwise.
StatusOr<DdsNaming> ParseDdsNaming(const std::string& text, const std::string& field);
/// "dds" | "ros2".
const char* DdsNamingName(DdsNaming naming);

/// The DDS topic names of the four topics under `naming`.
struct DrcTopicNames {
  const char* state;            ///< drc_state | rt/drc_state
  const char* control;          ///< drc_control | rt/drc_control
  const char* tighten_request;  ///< drc_tighten_request | rt/drc_tighten_request
  const char* tighten_reply;    ///< drc_tighten_reply | rt/drc_tighten_reply
};
/// The topic names of `naming` (idl_codec.h's or ros2_codec.h's).
DrcTopicNames TopicNamesOf(DdsNaming naming);

/// What a ROS 2 peer's default history keeps (rmw_qos_profile_default:
/// keep-last 10, reliable, volatile).
inline constexpr int kRos2DefaultDepth = 10;
/// The depth of drcd's ROS 2 readers and writers. ROS 2 messages have no
/// key, so every controller's measurements (and answers) share one
/// instance: keep-last 1, as under kDds, would let one controller's
/// measurement replace another's before drcd takes it. 256 keeps a burst of
/// 256 controllers' samples between two takes (drcd takes in batches as
/// soon as they arrive). History is not a requested/offered policy, so the
/// depth does not stop a ROS 2 peer with its default 10 from matching.
inline constexpr int kRos2HistoryDepth = 256;

/// The QoS of the four topics under kRos2, for topics, readers and writers:
/// what a ROS 2 peer with the default profile matches (reliable, volatile,
/// keep-last), keep-last kRos2HistoryDepth, reliable with max blocking 1 s
/// (ROS 2 blocks without bound; blocking time is not matched), no
/// autodispose (as rmw_cyclonedds), and data representation XCDR1 only:
/// rmw_cyclonedds's types allow XCDR1 only, and a reader offered XCDR2 by
/// a writer does not match it. The caller owns it (dds_delete_qos).
dds_qos_t* CreateRos2Qos();

/// The QoS of `naming`: CreateControlQos() or CreateRos2Qos().
dds_qos_t* CreateQos(DdsNaming naming);

/// drcd's four topics, in one participant.
struct DrcTopics {
  dds_entity_t state = 0;            ///< drc_state, StateMeasurement
  dds_entity_t control = 0;          ///< drc_control, ControlAction
  dds_entity_t tighten_request = 0;  ///< drc_tighten_request, TightenRequest
  dds_entity_t tighten_reply = 0;    ///< drc_tighten_reply, TightenReply
};

/// Creates (or finds) the four topics of `naming` in `participant` with
/// `qos` (CreateQos(naming)); the participant owns them. kUnavailable
/// naming the topic on failure.
StatusOr<DrcTopics> CreateTopics(dds_entity_t participant, const dds_qos_t* qos,
                                 DdsNaming naming = DdsNaming::kDds);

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

/// Creates the topics of `naming` (CreateTopics) and `side`'s four readers
/// and writers in `participant`, all with CreateQos(naming) (drcd and every
/// client must use the same naming and QoS: a mismatch leaves reader and
/// writer unmatched without an error). The participant owns them.
/// kUnavailable naming the failed call.
StatusOr<DrcEndpoints> CreateEndpoints(dds_entity_t participant, DrcSide side, DdsNaming naming = DdsNaming::kDds);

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
