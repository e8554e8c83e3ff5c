#pragma once

// Which state measurements drcd solves, and in what order: the DDS adapter's
// admission rules, kept apart from DDS so they are tested without it.
//  - One controller's measurements are solved one at a time, in seq order.
//  - A measurement older than the controller's last answered seq is stale:
//    dropped, not solved (a late state must not move the controller).
//  - The last answered seq again gets the same answer again, without a solve
//    (a client that missed the answer repeats its measurement).
//  - A newer measurement replaces one still waiting (only the latest state
//    matters to a control loop).

#include <chrono>
#include <cstddef>
#include <deque>
#include <map>
#include <optional>
#include <string>

#include "api/dds/idl_codec.h"

namespace drc::server_dds {

/// A measurement waiting for a solve, with when it arrived.
struct PendingMeasurement {
  api::dds::StateMeasurementValues measurement;
  std::chrono::steady_clock::time_point received_at;
};

/// What Offer did with a measurement.
enum class Admission {
  kQueued,    ///< it waits for a solve
  kReplaced,  ///< it waits, and an older waiting one was dropped
  kStale,     ///< dropped: its seq is below the last answered, or below or at the one waiting
  kRepeat,    ///< its seq was answered already: `repeat` holds that answer
  kOverload,  ///< dropped: too many controllers have measurements in flight
};

/// The admission state of every controller seen. Not thread-safe: the
/// adapter holds one mutex around it.
class MeasurementInbox {
 public:
  /// `max_controllers` bounds the controllers tracked (answers cached).
  explicit MeasurementInbox(size_t max_controllers = 4096) : max_controllers_(max_controllers) {}

  /// Admits `pending`; on kRepeat, `*repeat` is the cached answer.
  Admission Offer(PendingMeasurement pending, api::dds::ControlActionValues* repeat);

  /// The next measurement to solve: the oldest-arrived one of a controller
  /// not being solved now, which is then marked busy until Finish.
  std::optional<PendingMeasurement> TakeNext();

  /// Records `answer` as the answer to controller `answer.controller_id`'s
  /// seq `answer.seq` and clears its busy mark. `remember` false (e.g. an
  /// unknown controller) forgets the controller instead.
  void Finish(const api::dds::ControlActionValues& answer, bool remember);

  /// Measurements waiting.
  size_t waiting() const { return waiting_; }

 private:
  struct ControllerSlot {
    std::optional<PendingMeasurement> waiting;
    bool busy = false;
    std::optional<api::dds::ControlActionValues> last_answer;
  };
  size_t max_controllers_;
  size_t waiting_ = 0;
  std::map<std::string, ControllerSlot> slots_;
  /// Controllers with a waiting measurement, in arrival order (may hold
  /// ids whose measurement was taken since; TakeNext skips them).
  std::deque<std::string> arrival_order_;
};

}  // namespace drc::server_dds
