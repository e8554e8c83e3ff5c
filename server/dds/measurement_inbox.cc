#include "server/dds/measurement_inbox.h"

namespace drc::server_dds {

Admission MeasurementInbox::Offer(PendingMeasurement pending, api::dds::ControlActionValues* repeat) {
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
      *repeat = *slot.last_answer;
      return Admission::kRepeat;
    }
    if (seq < slot.last_answer->seq) return Admission::kStale;
  }
  if (slot.waiting) {
    if (seq <= slot.waiting->measurement.seq) return Admission::kStale;
    slot.waiting = std::move(pending);
    return Admission::kReplaced;
  }
  slot.waiting = std::move(pending);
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
    slot->second.busy = true;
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
  if (remember == Remember::kNothing) return;
  slot.last_answer = answer;
  // A waiting measurement that is not newer than the answer is stale now.
  if (slot.waiting && slot.waiting->measurement.seq <= answer.seq) {
    slot.waiting.reset();
    --waiting_;
  }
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
