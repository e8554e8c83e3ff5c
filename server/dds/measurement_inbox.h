#pragma once

// Which state measurements drcd solves, and in what order: the DDS adapter's
// admission rules, kept apart from DDS so they are tested without it.
//  - One controller's measurements are solved one at a time, in seq order.
//  - A measurement older than the controller's last answered seq, or than
//    the one being solved or waiting, is stale: not solved (a late state
//    must not move the controller) but answered "stale", so that its plant
//    learns that someone else's measurements won.
//  - The last answered seq again gets the same answer again, without a solve
//    (a client that missed the answer repeats its measurement); the seq
//    being solved or waiting again is in flight: its answer is coming.
//  - A newer measurement replaces one still waiting (only the latest state
//    matters to a control loop).
//  - ForgetSeqHistory (an HTTP reset of the controller) clears what the
//    rules above compare against: a plant that starts again at seq 0 after
//    the reset is answered, whatever seq was answered before it.

#include <chrono>
#include <cstdint>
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
  kStale,     ///< not solved: its seq is below the last answered, the running or the waiting one;
              ///< `answer` holds the "stale" answer to publish
  kInFlight,  ///< not queued again: its seq is being solved or waiting, and will be answered
  kRepeat,    ///< its seq was answered already: `answer` holds that answer
  kOverload,  ///< dropped: every tracked controller has a measurement in flight
};

/// What Finish remembers of an answer.
enum class Remember {
  kAnswer,    ///< the answer of this seq (a step, or bad data): a repeat gets it again
  kNothing,   ///< a temporary failure (deadline, unavailable): a repeat is solved again
  kForget,    ///< not a controller: forget it entirely
};

/// The admission state of every controller seen. Not thread-safe: the
/// adapter holds one mutex around it.
class MeasurementInbox {
 public:
  /// `max_controllers` bounds the controllers tracked (answers cached);
  /// beyond it the least recently answered idle one is forgotten.
  explicit MeasurementInbox(size_t max_controllers = 4096) : max_controllers_(max_controllers) {}

  /// Admits `pending`; on kRepeat `*answer` is the cached answer, on
  /// kStale the "stale" answer (no u; error_field "/seq"; the message names
  /// the newer seq). Otherwise `*answer` is untouched.
  Admission Offer(PendingMeasurement pending, api::dds::ControlActionValues* answer);

  /// The next measurement to solve: the oldest-arrived one of a controller
  /// not being solved now, which is then marked busy until Finish.
  std::optional<PendingMeasurement> TakeNext();

  /// Clears controller `answer.controller_id`'s busy mark and keeps what
  /// `remember` says of `answer` (the answer to its seq `answer.seq`); an
  /// answer to a measurement taken before a ForgetSeqHistory of its
  /// controller is not remembered.
  void Finish(const api::dds::ControlActionValues& answer, Remember remember);

  /// Forgets controller `controller_id`'s seq history (its last answer, and
  /// the order of a measurement waiting or being solved), so that any seq
  /// of it is admitted next. A waiting measurement stays, and is solved
  /// unless a new one replaces it. Nothing happens for an unknown id.
  void ForgetSeqHistory(const std::string& controller_id);

  /// Measurements waiting.
  size_t waiting() const { return waiting_; }

 private:
  struct ControllerSlot {
    std::optional<PendingMeasurement> waiting;
    bool waiting_predates_reset = false;  ///< any seq replaces it
    bool busy = false;
    std::uint64_t running_seq = 0;        ///< the seq being solved, when busy
    bool running_predates_reset = false;  ///< its answer is not remembered
    std::optional<api::dds::ControlActionValues> last_answer;
    std::uint64_t last_used = 0;  ///< the use counter at its last Offer or Finish
  };
  /// Forgets the least recently used controller with nothing waiting or
  /// running; false if there is none.
  bool EvictIdle();
  size_t max_controllers_;
  size_t waiting_ = 0;
  std::uint64_t uses_ = 0;
  std::map<std::string, ControllerSlot> slots_;
  /// Controllers with a waiting measurement, in arrival order (may hold
  /// ids whose measurement was taken since; TakeNext skips them).
  std::deque<std::string> arrival_order_;
};

}  // namespace drc::server_dds
