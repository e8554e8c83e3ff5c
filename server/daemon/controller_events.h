#pragma once

// ControllerEventHub: the live feed of GET /v1/controllers/{id}/events.
//
// The controller registry publishes every step, reset and delete it applies
// (HTTP or DDS; never a replayed keyed answer); each open event stream reads
// them as server-sent events:
//   event: controller   first, the snapshot the route gives Open (the
//                       Controller JSON with its creation "body")
//   event: step         one per step, `id:` its k; the StepResponse JSON
//                       plus "x", the measured state
//   event: reset        the Controller JSON after a reset
//   event: deleted      {"id": ..}; the stream then ends
//   event: dropped      {"missed": n}: this reader fell behind and n events
//                       were evicted before it read them
//   ": keepalive"       a comment line after `keepalive` without events
// On open, the steps buffered since the last reset are replayed first,
// oldest first, so a page opened mid-run draws the recent trajectory.
//
// Policies. Publishing never waits for a reader: it appends to the
// controller's buffer under that buffer's mutex and wakes the readers;
// readers copy out what they have not sent. A buffer holds at most
// `buffered_events` events and `buffered_bytes_per_controller` bytes (the
// oldest go first); all buffers together at most `buffered_bytes_total`
// (past it, the publishing controller's buffer keeps only its newest
// event). At most `max_streams` streams are open at once (Open fails with
// kResourceExhausted beyond: the route answers 503 + Retry-After).
//
// Scope: a hub sees the steps of its own process. With several replicas on
// one store, a stream shows the steps its replica applied.
//
// Thread-safety: every member may be called from any thread at once.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"
#include "server/http/http_types.h"

namespace drc::daemon {

/// Bounds of a ControllerEventHub (see the file comment).
struct ControllerEventHubOptions {
  /// Events buffered per controller for late and slow readers (>= 1).
  int buffered_events = 256;
  /// Bytes of formatted events buffered per controller.
  std::size_t buffered_bytes_per_controller = std::size_t{1} << 20;
  /// Bytes of formatted events buffered over all controllers.
  std::size_t buffered_bytes_total = std::size_t{64} << 20;
  /// Event streams open at once (>= 1).
  int max_streams = 16;
  /// A stream without events sends ": keepalive" this often, so proxies
  /// and browsers keep the connection and a vanished peer is noticed.
  std::chrono::milliseconds keepalive{15000};
};

/// The per-controller buffers and the streams reading them.
class ControllerEventHub {
 public:
  explicit ControllerEventHub(ControllerEventHubOptions options = {});
  ~ControllerEventHub();
  ControllerEventHub(const ControllerEventHub&) = delete;
  ControllerEventHub& operator=(const ControllerEventHub&) = delete;

  /// A step of controller `id`: `step` is its StepResponse JSON and
  /// `measured_state` the request's x (length n). Never blocks on readers.
  void PublishStep(const std::string& id, const nlohmann::json& measured_state, const nlohmann::json& step);
  /// A reset of controller `id` (`controller` is the Controller JSON after
  /// it): the buffered steps are discarded, the trajectory starts over.
  void PublishReset(const std::string& id, const nlohmann::json& controller);
  /// Controller `id` was deleted: its readers get `deleted` and their
  /// streams end; the buffer is released.
  void PublishDeleted(const std::string& id);

  /// Opens a stream of controller `id` that first sends `snapshot` as the
  /// `controller` event. The caller has checked that the requester owns
  /// `id`. kResourceExhausted when `max_streams` streams are open.
  StatusOr<std::shared_ptr<http::ResponseStream>> Open(const std::string& id, nlohmann::json snapshot);

  /// Streams open now (for the gauge and tests).
  int open_streams() const;
  /// Bytes buffered over all controllers now.
  std::size_t buffered_bytes() const;

  struct Channel;

 private:
  class Stream;
  std::shared_ptr<Channel> ChannelFor(const std::string& id, bool create);
  void Append(const std::string& id, std::string name, const nlohmann::json& data, std::int64_t event_id,
              bool starts_over);

  const ControllerEventHubOptions options_;
  mutable std::mutex channels_mutex_;
  std::map<std::string, std::shared_ptr<Channel>> channels_;
  // Shared with the streams, which may outlive the hub's last publish.
  struct Counters;
  std::shared_ptr<Counters> counters_;
};

/// Formats one server-sent event: `event: name`, `id: event_id` when
/// event_id >= 0, `data:` the JSON on one line, and the blank line.
std::string FormatServerSentEvent(const std::string& name, const nlohmann::json& data, std::int64_t event_id = -1);

}  // namespace drc::daemon
