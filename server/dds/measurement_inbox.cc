#include "server/dds/measurement_inbox.h"

namespace drc::server_dds {
namespace {

// The answer to a measurement that `newer_seq` (`which`) has overtaken.
api::dds::ControlActionValues StaleAnswer(const api::dds::StateMeasurementValues& measurement,
                                          std::uint64_t newer_seq, const char* which) {
  api::dds::ControlActionValues answer;
  answer.controller_id = measurement.controller_id;
  answer.seq = measurement.seq;
  answer.status = "stale";
  answer.error_field = "/seq";
  answer.error_message = "seq " + std::to_string(measurement.seq) + " is older than seq " +
                         std::to_string(newer_seq) + ", " + which +
                         " for this controller: not solved. Publish a newer seq, or reset the controller over "
                         "HTTP (POST /v1/controllers/{id}/reset), which clears its seq history";
  return answer;
}

}  // namespace

Admission MeasurementInbox::Offer(PendingMeasurement pending, api::dds::ControlActionValues* answer) {
  const std::string id = pending.measurement.controller_id;
  auto found = slots_.find(id);
  if (found == slots_.end()) {
    if (slots_.size() >= max_controllers_ && !EvictIdle()) return Admission::kOverload;
    found = slots_.emplace(id, ControllerSlot{}).first;
  }
  ControllerSlot& slot = found->second;
  slot.last_used = ++uses_;
  const std::uint64_t seq = pending.measurement.seq;
  if (slot.last_answer) {
    if (seq == slot.last_answer->seq) {
      *answer = *slot.last_answer;
      return Admission::kRepeat;
    }
    if (seq < slot.last_answer->seq) {
      *answer = StaleAnswer(pending.measurement, slot.last_answer->seq, "answered already");
      return Admission::kStale;
    }
  }
  if (slot.busy && !slot.running_predates_reset) {
    if (seq == slot.running_seq) return Admission::kInFlight;
    if (seq < slot.running_seq) {
      *answer = StaleAnswer(pending.measurement, slot.running_seq, "being solved");
      return Admission::kStale;
    }
  }
  if (slot.waiting) {
    if (!slot.waiting_predates_reset) {
      const std::uint64_t waiting_seq = slot.waiting->measurement.seq;
      if (seq == waiting_seq) return Admission::kInFlight;
      if (seq < waiting_seq) {
        *answer = StaleAnswer(pending.measurement, waiting_seq, "waiting to be solved");
        return Admission::kStale;
      }
    }
    slot.waiting = std::move(pending);
    slot.waiting_predates_reset = false;
    return Admission::kReplaced;
  }
  slot.waiting = std::move(pending);
  slot.waiting_predates_reset = false;
  ++waiting_;
  arrival_order_.push_back(id);
  return Admission::kQueued;
}

std::optional<PendingMeasurement> MeasurementInbox::TakeNext() {
  for (auto it = arrival_order_.begin(); it != arrival_order_.end();) {
    auto slot = slots_.find(*it);
    if (slot == slots_.end() || !slot->second.waiting) {
      it = arrival_order_.erase(it);  // taken, replaced into a later entry, or forgotten
      continue;
    }
    if (slot->second.busy) {
      ++it;
      continue;
    }
    PendingMeasurement taken = std::move(*slot->second.waiting);
    slot->second.waiting.reset();
    slot->second.waiting_predates_reset = false;
    slot->second.busy = true;
    slot->second.running_seq = taken.measurement.seq;
    slot->second.running_predates_reset = false;
    --waiting_;
    arrival_order_.erase(it);
    return taken;
  }
  return std::nullopt;
}

void MeasurementInbox::Finish(const api::dds::ControlActionValues& answer, Remember remember) {
  auto found = slots_.find(answer.controller_id);
  if (found == slots_.end()) return;
  ControllerSlot& slot = found->second;
  slot.busy = false;
  slot.last_used = ++uses_;
  if (remember == Remember::kForget) {
    if (slot.waiting) --waiting_;
    slots_.erase(found);
    return;
  }
  const bool predates_reset = slot.running_predates_reset;
  slot.running_predates_reset = false;
  if (remember == Remember::kNothing || predates_reset) return;
  // A measurement waiting now was admitted with a seq above this one
  // (Offer compares with the running seq), so none becomes stale here.
  slot.last_answer = answer;
}

void MeasurementInbox::ForgetSeqHistory(const std::string& controller_id) {
  auto found = slots_.find(controller_id);
  if (found == slots_.end()) return;
  ControllerSlot& slot = found->second;
  slot.last_answer.reset();
  slot.running_predates_reset = slot.busy;
  slot.waiting_predates_reset = slot.waiting.has_value();
}

bool MeasurementInbox::EvictIdle() {
  auto oldest = slots_.end();
  for (auto it = slots_.begin(); it != slots_.end(); ++it) {
    if (it->second.busy || it->second.waiting) continue;
    if (oldest == slots_.end() || it->second.last_used < oldest->second.last_used) oldest = it;
  }
  if (oldest == slots_.end()) return false;
  slots_.erase(oldest);
  return true;
}

}  // namespace drc::server_dds
