#pragma once

// drcd's DDS endpoint: subscribes to drc_state and
// drc_tighten_request, submits each sample to the DdsService (so to the
// same worker pool as HTTP) and publishes the answer on drc_control or
// drc_tighten_reply. Under DdsNaming::kRos2 the same four topics go by
// ROS 2's names and types (rt/drc_state, drc::msg::dds_::StateMeasurement_,
// api/dds/ros2_codec.h); everything past decoding is the same. QoS:
// api/dds/dds_entities.h. Admission of measurements: measurement_inbox.h.
//
// Threads: one DDS thread waits on a waitset (both readers and a guard
// condition for shutdown), takes samples and files them; `dispatchers`
// threads take filed work and block on the service. Neither kind solves:
// solving happens in the worker processes. No exception leaves a thread.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <dds/dds.h>

#include "api/dds/dds_entities.h"
#include "server/dds/dds_service.h"
#include "server/dds/measurement_inbox.h"

namespace drc::server_dds {

/// Settings of the endpoint. Ceres-style inline defaults.
struct DdsAdapterOptions {
  std::uint32_t domain_id = 0;  ///< DDS domain, 0..230
  /// Cyclone configuration (XML, or file:// URIs); empty pins DDS to
  /// loopback (api::dds::LoopbackConfigXml()).
  std::string config;
  /// How long a measurement or tightening may take from its arrival.
  std::chrono::milliseconds deadline{10000};
  /// The topics' names and types: api/drc.idl's, or ROS 2's (--dds-naming).
  api::dds::DdsNaming naming = api::dds::DdsNaming::kDds;
  int dispatchers = 4;                ///< threads waiting on the service
  size_t max_waiting_tightenings = 64;  ///< beyond it, replies "unavailable"

  /// Ok when the values are usable; otherwise kInvalidArgument at field
  /// "/dds" saying which value is out of range.
  Status Validate() const;
};

/// Callbacks for metrics; any may be empty. Called from the adapter's
/// threads; they must be thread-safe and must not throw.
struct DdsObserver {
  /// A sample arrived on `topic`: drc_state or drc_tighten_request under
  /// either naming (so that metrics keep their labels); likewise below.
  std::function<void(const std::string& topic)> received;
  /// An answer to a sample of `topic` was published `seconds` after arrival.
  std::function<void(const std::string& topic, double seconds)> answered;
  /// A sample was dropped unsolved, with why ("stale": answered stale,
  /// "replaced", "overload": answered unavailable, "invalid": answered
  /// invalid_argument unless its controller_id is over the length limit),
  /// or its answer could not be written ("unpublished": dds_write failed),
  /// or another replica answers its controller ("other_replica": not
  /// answered here), or the store could not tell whether this replica does
  /// ("store_unavailable": not answered, a repeat is solved again).
  std::function<void(const std::string& reason)> dropped;
};

/// What /readyz says about the endpoint.
struct DdsStatus {
  std::uint32_t domain_id = 0;     ///< the domain joined
  bool participant_alive = false;  ///< the entities exist and the receive thread runs
  int control_subscribers = 0;  ///< readers matched by the drc_control writer
  int state_publishers = 0;     ///< writers matched by the drc_state reader
  size_t waiting_measurements = 0;
};

/// The running endpoint. Start, then Stop (or destroy) once.
class DdsAdapter {
 public:
  /// Creates the domain, participant, topics, readers and writers and
  /// starts the threads. kUnavailable with Cyclone's reason if any DDS call
  /// fails, kInvalidArgument for bad options. `service` must outlive it.
  static StatusOr<std::unique_ptr<DdsAdapter>> Start(const DdsAdapterOptions& options, DdsService& service,
                                                     DdsObserver observer = {});
  ~DdsAdapter();
  DdsAdapter(const DdsAdapter&) = delete;
  DdsAdapter& operator=(const DdsAdapter&) = delete;

  /// Stops taking samples, lets the dispatchers finish and publish what is
  /// being solved, and deletes the DDS entities. Idempotent.
  void Stop();

  /// The endpoint's state for /readyz.
  DdsStatus Describe();

  /// Forgets controller `controller_id`'s seq history
  /// (MeasurementInbox::ForgetSeqHistory): called after an HTTP reset of
  /// it, so that its plant may start again at any seq. Thread-safe; cheap.
  void ForgetSeqHistory(const std::string& controller_id);

 private:
  DdsAdapter(const DdsAdapterOptions& options, DdsService& service, DdsObserver observer);
  Status CreateEntities();
  void ReceiveLoop();
  void TakeMeasurements();
  void TakeTightenRequests();
  void DispatchLoop();
  void Publish(const api::dds::ControlActionValues& action, std::chrono::steady_clock::time_point received_at);
  void Publish(api::dds::TightenReplyValues& reply, std::chrono::steady_clock::time_point received_at);
  void Drop(const std::string& reason);
  /// Whether the topics carry ROS 2's types (api/dds/ros2_codec.h).
  bool ros2() const { return options_.naming == api::dds::DdsNaming::kRos2; }
  /// Remembers (or forgets) that another replica answers `controller_id`,
  /// so that this one gives none of its immediate answers either. Under
  /// mutex_.
  void NoteAnsweredElsewhereLocked(const std::string& controller_id, bool elsewhere);

  struct PendingTighten {
    api::dds::TightenRequestValues request;
    std::chrono::steady_clock::time_point received_at;
  };

  DdsAdapterOptions options_;
  DdsService& service_;
  DdsObserver observer_;

  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
  dds_entity_t state_reader_ = 0;
  dds_entity_t control_writer_ = 0;
  dds_entity_t tighten_reader_ = 0;
  dds_entity_t tighten_writer_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t stop_condition_ = 0;
  std::mutex entities_mutex_;  ///< Describe against Stop's deletion
  bool deleted_ = false;        ///< guarded by entities_mutex_
  std::atomic<bool> receiving_{true};  ///< false once a Cyclone call of the endpoint failed

  std::mutex mutex_;
  std::condition_variable work_ready_;
  MeasurementInbox inbox_;
  /// Controllers whose last check said another replica answers them (at
  /// most kMaxAnsweredElsewhere; cleared when full).
  static constexpr std::size_t kMaxAnsweredElsewhere = 4096;
  std::set<std::string> answered_elsewhere_;
  std::deque<PendingTighten> tightenings_;
  bool stopping_ = false;
  std::atomic<bool> stopped_{false};

  std::thread receiver_;
  std::vector<std::thread> dispatchers_;
};

}  // namespace drc::server_dds
