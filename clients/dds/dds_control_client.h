#pragma once

// The plant's side of drcd's DDS endpoint (api/drc.idl): publish a state,
// wait for the control action that answers it. This is what a ROS 2 node
// would do with rclcpp publishers and subscriptions; here with Cyclone's C
// API, which ROS 2's default middleware uses underneath.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include <dds/dds.h>

#include "api/dds/dds_entities.h"
#include "api/dds/idl_codec.h"
#include "api/model.h"
#include "common/status.h"

namespace drc::dds_client {

/// One round trip's answer and what it took.
struct ControlExchange {
  api::dds::ControlActionValues action;
  double round_trip_ms = 0;  ///< from the first publication to the answer
  int attempts = 1;          ///< publications of the measurement (1 + retries)
};

/// A DDS participant with the four topics' readers and writers. Not
/// thread-safe: one control loop per client.
class DdsControlClient {
 public:
  /// Joins domain `domain_id` with `config` (empty: loopback only, as
  /// drcd's default), on the topics of `naming` (drcd's --dds-naming).
  /// kUnavailable with Cyclone's reason on failure.
  static StatusOr<std::unique_ptr<DdsControlClient>> Connect(std::uint32_t domain_id, const std::string& config,
                                                             api::dds::DdsNaming naming = api::dds::DdsNaming::kDds);
  ~DdsControlClient();
  DdsControlClient(const DdsControlClient&) = delete;
  DdsControlClient& operator=(const DdsControlClient&) = delete;

  /// Waits until a drcd subscribes to our drc_state and drc_tighten_request
  /// writers; kDeadlineExceeded after `timeout`.
  Status WaitForServer(std::chrono::milliseconds timeout);

  /// Publishes x as measurement `seq` of `controller_id` and waits for the
  /// ControlAction with that seq. If none comes within `retry_after` the
  /// same measurement is published again (drcd answers a repeated seq
  /// without solving twice), so a restarted drcd picks the loop up; after
  /// `deadline` kDeadlineExceeded. A ControlAction with an error status
  /// (or "stale") is an answer, not a failure: the caller reads
  /// action.status. kInvalidArgument at "/x" or "/controller_id" for a
  /// measurement over api/drc.idl's bounds, which Cyclone would not send.
  StatusOr<ControlExchange> Exchange(const std::string& controller_id, std::uint64_t seq, const api::Vector& x,
                                     std::chrono::milliseconds retry_after, std::chrono::milliseconds deadline);

  /// Sends `request` as (client_id, request_id) and waits for its reply, as
  /// Exchange does. kInvalidArgument at "/constraint" for svm/mlp (HTTP only).
  StatusOr<api::dds::TightenReplyValues> Tighten(const api::TightenRequest& request, const std::string& client_id,
                                                 std::uint64_t request_id, std::chrono::milliseconds retry_after,
                                                 std::chrono::milliseconds deadline);

 private:
  DdsControlClient() = default;
  Status CreateEntities(std::uint32_t domain_id, const std::string& config);
  /// Whether the topics carry ROS 2's types (api/dds/ros2_codec.h).
  bool ros2() const { return naming_ == api::dds::DdsNaming::kRos2; }

  api::dds::DdsNaming naming_ = api::dds::DdsNaming::kDds;  ///< Connect's naming

  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
  dds_entity_t state_writer_ = 0;
  dds_entity_t control_reader_ = 0;
  dds_entity_t tighten_writer_ = 0;
  dds_entity_t reply_reader_ = 0;
  dds_entity_t control_waitset_ = 0;  ///< triggers on drc_control samples
  dds_entity_t reply_waitset_ = 0;    ///< triggers on drc_tighten_reply samples
};

}  // namespace drc::dds_client
