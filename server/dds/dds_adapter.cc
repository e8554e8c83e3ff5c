#include "server/dds/dds_adapter.h"

#include <cstring>
#include <exception>

#include "api/dds/dds_entities.h"
#include "api/dds/idl_codec.h"
#include "api/dds/ros2_codec.h"

namespace drc::server_dds {
namespace {

using Clock = std::chrono::steady_clock;
using api::dds::DdsError;

constexpr std::uint32_t kMaxDomainId = 230;  // DDSI's port mapping allows 0..232
constexpr int kTakeBatch = 16;

// What the inbox keeps of a step's outcome: a solve's answer or a verdict
// on the data is the answer to that seq; a temporary failure is not (a
// repeat is solved again; a passed deadline left the controller as it
// was); an unknown id is forgotten, so ids that name nothing do not fill it.
Remember RememberOf(const StatusOr<api::StepResponse>& step) {
  if (step.ok()) return Remember::kAnswer;
  switch (step.status().code()) {
    case StatusCode::kNotFound: return Remember::kForget;
    case StatusCode::kInvalidArgument:
    case StatusCode::kResourceExhausted: return Remember::kAnswer;
    default: return Remember::kNothing;
  }
}

// The service promises not to throw; a bug that does must not take drcd
// down with a dispatcher thread.
template <typename T, typename Call>
StatusOr<T> Guarded(Call call) {
  try {
    return call();
  } catch (const std::exception& error) {
    return Status(StatusCode::kInternal, std::string("the service failed: ") + error.what());
  } catch (...) {
    return Status(StatusCode::kInternal, "the service failed");
  }
}

}  // namespace

Status DdsAdapterOptions::Validate() const {
  auto fail = [](std::string reason) { return Status::Invalid("/dds", std::move(reason)); };
  if (domain_id > kMaxDomainId) return fail("the DDS domain id must be 0.." + std::to_string(kMaxDomainId));
  if (deadline.count() < 1) return fail("the DDS deadline must be at least 1 ms");
  if (dispatchers < 1 || dispatchers > 64) return fail("dispatchers must be 1..64");
  if (max_waiting_tightenings < 1) return fail("max_waiting_tightenings must be at least 1");
  return Status();
}

StatusOr<std::unique_ptr<DdsAdapter>> DdsAdapter::Start(const DdsAdapterOptions& options, DdsService& service,
                                                        DdsObserver observer) {
  if (Status valid = options.Validate(); !valid.ok()) return valid;
  std::unique_ptr<DdsAdapter> adapter(new DdsAdapter(options, service, std::move(observer)));
  if (Status created = adapter->CreateEntities(); !created.ok()) {
    adapter->stopped_ = true;
    // Best effort: the creation's own failure is the one reported.
    if (adapter->participant_ > 0) (void)dds_delete(adapter->participant_);
    if (adapter->domain_ > 0) (void)dds_delete(adapter->domain_);
    return created;
  }
  adapter->receiver_ = std::thread([raw = adapter.get()] { raw->ReceiveLoop(); });
  for (int i = 0; i < options.dispatchers; ++i) {
    adapter->dispatchers_.emplace_back([raw = adapter.get()] { raw->DispatchLoop(); });
  }
  return adapter;
}

DdsAdapter::DdsAdapter(const DdsAdapterOptions& options, DdsService& service, DdsObserver observer)
    : options_(options), service_(service), observer_(std::move(observer)) {}

DdsAdapter::~DdsAdapter() { Stop(); }

Status DdsAdapter::CreateEntities() {
  StatusOr<dds_entity_t> participant =
      api::dds::CreateConfiguredParticipant(options_.domain_id, options_.config, &domain_);
  if (!participant.ok()) return participant.status();
  participant_ = *participant;
  StatusOr<api::dds::DrcEndpoints> endpoints =
      api::dds::CreateEndpoints(participant_, api::dds::DrcSide::kDaemon, options_.naming);
  if (!endpoints.ok()) return endpoints.status();
  state_reader_ = endpoints->state;
  control_writer_ = endpoints->control;
  tighten_reader_ = endpoints->tighten_request;
  tighten_writer_ = endpoints->tighten_reply;

  waitset_ = dds_create_waitset(participant_);
  if (waitset_ < 0) return DdsError("dds_create_waitset", waitset_);
  stop_condition_ = dds_create_guardcondition(participant_);
  if (stop_condition_ < 0) return DdsError("dds_create_guardcondition", stop_condition_);
  const dds_entity_t state_ready = dds_create_readcondition(state_reader_, DDS_ANY_STATE);
  const dds_entity_t tighten_ready = dds_create_readcondition(tighten_reader_, DDS_ANY_STATE);
  if (state_ready < 0) return DdsError("dds_create_readcondition drc_state", state_ready);
  if (tighten_ready < 0) return DdsError("dds_create_readcondition drc_tighten_request", tighten_ready);
  for (dds_entity_t condition : {state_ready, tighten_ready, stop_condition_}) {
    const dds_return_t rc = dds_waitset_attach(waitset_, condition, condition);
    if (rc < 0) return DdsError("dds_waitset_attach", rc);
  }
  return Status();
}

void DdsAdapter::ReceiveLoop() {
  dds_attach_t triggered[3];
  for (;;) {
    const dds_return_t rc = dds_waitset_wait(waitset_, triggered, 3, DDS_SECS(1));
    if (rc < 0) {
      // Stop deletes the waitset only after this thread is joined: this is
      // a real failure, and /readyz says so.
      receiving_ = false;
      return;
    }
    // stopped_ as well: Stop still ends this loop (within the 1 s wait) if
    // setting the guard condition failed.
    bool stop = false;
    if (dds_read_guardcondition(stop_condition_, &stop) < 0) {
      receiving_ = false;
      return;
    }
    if (stop || stopped_) break;
    TakeMeasurements();
    TakeTightenRequests();
  }
}

void DdsAdapter::TakeMeasurements() {
  void* samples[kTakeBatch] = {};
  dds_sample_info_t infos[kTakeBatch];
  for (;;) {
    const dds_return_t taken = dds_take(state_reader_, samples, infos, kTakeBatch, kTakeBatch);
    if (taken < 0) receiving_ = false;  // /readyz reports the participant down
    if (taken <= 0) return;
    const Clock::time_point now = Clock::now();
    std::vector<api::dds::ControlActionValues> immediate;
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;  // an instance state change, not a measurement
      if (observer_.received) observer_.received(api::dds::kStateTopic);
      // A ROS 2 sample is viewed as its api/drc.idl twin (same fields).
      const drc_StateMeasurement sample =
          ros2() ? api::dds::FromRos2Sample(*static_cast<const drc_msg_dds__StateMeasurement_*>(samples[i]))
                 : *static_cast<const drc_StateMeasurement*>(samples[i]);
      StatusOr<api::dds::StateMeasurementValues> measurement = api::dds::DecodeStateMeasurement(sample);
      if (!measurement.ok()) {
        Drop("invalid");
        // An id longer than any drcd issues names no controller, and an
        // answer would echo the sample's size back: not answered.
        const size_t id_length =
            sample.controller_id == nullptr ? 0 : strnlen(sample.controller_id, api::dds::kMaxControllerIdLength + 1);
        if (id_length > api::dds::kMaxControllerIdLength) continue;
        const std::string id = sample.controller_id == nullptr ? "" : sample.controller_id;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (answered_elsewhere_.count(id) != 0) continue;  // that replica answers it
        }
        immediate.push_back(api::dds::EncodeControlAction(id, sample.seq, measurement.status()));
        continue;
      }
      api::dds::ControlActionValues answer;
      Admission admission;
      bool elsewhere = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_) continue;  // unanswered: the client republishes to the next drcd
        elsewhere = answered_elsewhere_.count(measurement->controller_id) != 0;
        admission = inbox_.Offer({std::move(*measurement), now}, &answer);
      }
      // The immediate answers (stale, overload, a repeat) are the answering
      // replica's to give; a queued one is checked again before its solve.
      if (elsewhere && admission != Admission::kQueued && admission != Admission::kReplaced &&
          admission != Admission::kInFlight) {
        Drop("other_replica");
        continue;
      }
      switch (admission) {
        case Admission::kQueued: break;
        case Admission::kInFlight: break;  // the solve under way answers it
        case Admission::kReplaced: Drop("replaced"); break;
        case Admission::kStale:
          immediate.push_back(std::move(answer));
          Drop("stale");
          break;
        case Admission::kOverload:
          immediate.push_back(api::dds::EncodeControlAction(
              sample.controller_id, sample.seq,
              Status(StatusCode::kUnavailable, "drcd is solving for too many controllers at once; retry later")));
          Drop("overload");
          break;
        case Admission::kRepeat: immediate.push_back(std::move(answer)); break;
      }
    }
    if (dds_return_loan(state_reader_, samples, taken) < 0) receiving_ = false;
    work_ready_.notify_all();
    for (const api::dds::ControlActionValues& action : immediate) Publish(action, now);
  }
}

void DdsAdapter::TakeTightenRequests() {
  void* samples[kTakeBatch] = {};
  dds_sample_info_t infos[kTakeBatch];
  for (;;) {
    const dds_return_t taken = dds_take(tighten_reader_, samples, infos, kTakeBatch, kTakeBatch);
    if (taken < 0) receiving_ = false;
    if (taken <= 0) return;
    const Clock::time_point now = Clock::now();
    std::vector<api::dds::TightenReplyValues> immediate;
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;
      if (observer_.received) observer_.received(api::dds::kTightenRequestTopic);
      api::dds::TightenRequestValues request =
          ros2() ? api::dds::CopyRos2TightenRequest(*static_cast<const drc_msg_dds__TightenRequest_*>(samples[i]))
                 : api::dds::CopyTightenRequest(*static_cast<const drc_TightenRequest*>(samples[i]));
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_ || tightenings_.size() >= options_.max_waiting_tightenings) {
        immediate.push_back(api::dds::EncodeTightenReply(
            request.client_id, request.request_id,
            Status(StatusCode::kUnavailable, "drcd's DDS tightening queue is full; retry later")));
        Drop("overload");
        continue;
      }
      tightenings_.push_back({std::move(request), now});
    }
    if (dds_return_loan(tighten_reader_, samples, taken) < 0) receiving_ = false;
    work_ready_.notify_all();
    for (api::dds::TightenReplyValues& reply : immediate) Publish(reply, now);
  }
}

void DdsAdapter::DispatchLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (stopping_) return;
    if (std::optional<PendingMeasurement> pending = inbox_.TakeNext()) {
      lock.unlock();
      const api::dds::StateMeasurementValues& measurement = pending->measurement;
      const StatusOr<bool> answers = Guarded<bool>([&] { return service_.Answers(measurement.controller_id); });
      if (!answers.ok() || !*answers) {
        // Another replica answers this controller (or, the store unreachable,
        // this one cannot tell whether it does: answering could make two
        // answers to one seq). It keeps no seq history of it, so it admits
        // any seq once the answering passes here.
        Drop(answers.ok() ? "other_replica" : "store_unavailable");
        lock.lock();
        if (answers.ok()) NoteAnsweredElsewhereLocked(measurement.controller_id, true);
        inbox_.Finish(api::dds::EncodeControlAction(measurement.controller_id, measurement.seq,
                                                    Status(StatusCode::kUnavailable, "answered by another replica")),
                      answers.ok() ? Remember::kForget : Remember::kNothing);
        work_ready_.notify_all();
        continue;
      }
      {
        std::lock_guard<std::mutex> answering(mutex_);
        NoteAnsweredElsewhereLocked(measurement.controller_id, false);
      }
      const StatusOr<api::StepResponse> step = Guarded<api::StepResponse>([&] {
        return service_.Step(measurement.controller_id, api::dds::ToStepRequest(measurement),
                             pending->received_at + options_.deadline);
      });
      const api::dds::ControlActionValues action =
          api::dds::EncodeControlAction(measurement.controller_id, measurement.seq, step);
      Publish(action, pending->received_at);
      lock.lock();
      inbox_.Finish(action, RememberOf(step));
      work_ready_.notify_all();
      continue;
    }
    if (!tightenings_.empty()) {
      PendingTighten pending = std::move(tightenings_.front());
      tightenings_.pop_front();
      lock.unlock();
      StatusOr<api::TightenRequest> request = api::dds::DecodeTightenRequest(pending.request);
      StatusOr<api::TightenResponse> response =
          request.ok() ? Guarded<api::TightenResponse>(
                             [&] { return service_.Tighten(*request, pending.received_at + options_.deadline); })
                       : StatusOr<api::TightenResponse>(request.status());
      api::dds::TightenReplyValues reply =
          api::dds::EncodeTightenReply(pending.request.client_id, pending.request.request_id, response);
      Publish(reply, pending.received_at);
      lock.lock();
      continue;
    }
    work_ready_.wait(lock);
  }
}

void DdsAdapter::NoteAnsweredElsewhereLocked(const std::string& controller_id, bool elsewhere) {
  if (!elsewhere) {
    answered_elsewhere_.erase(controller_id);
    return;
  }
  // Bounded: any DDS peer may send any number of ids. Forgetting them only
  // lets an immediate answer through until the next solve's check.
  if (answered_elsewhere_.size() >= kMaxAnsweredElsewhere) answered_elsewhere_.clear();
  answered_elsewhere_.insert(controller_id);
}

// Every thread that publishes is joined before Stop deletes the writers,
// and dds_write is thread-safe: publications need no lock of ours.
void DdsAdapter::Publish(const api::dds::ControlActionValues& action, Clock::time_point received_at) {
  const drc_ControlAction sample = action.View();
  const drc_msg_dds__ControlAction_ ros2_sample = api::dds::ToRos2Sample(sample);
  if (dds_write(control_writer_, ros2() ? static_cast<const void*>(&ros2_sample) : &sample) < 0) {
    Drop("unpublished");
    return;
  }
  if (observer_.answered) {
    observer_.answered(api::dds::kControlTopic, std::chrono::duration<double>(Clock::now() - received_at).count());
  }
}

void DdsAdapter::Publish(api::dds::TightenReplyValues& reply, Clock::time_point received_at) {
  const drc_TightenReply sample = reply.View();
  const drc_msg_dds__TightenReply_ ros2_sample = api::dds::ToRos2Sample(sample);
  if (dds_write(tighten_writer_, ros2() ? static_cast<const void*>(&ros2_sample) : &sample) < 0) {
    Drop("unpublished");
    return;
  }
  // Each request is its own instance: unregister it, or the writer would
  // keep every reply's instance for ever (a failure here would leak them:
  // /readyz reports it). ROS 2's keyless topic has one instance, which
  // stays registered while drcd runs.
  if (!ros2() && dds_unregister_instance(tighten_writer_, &sample) < 0) receiving_ = false;
  if (observer_.answered) {
    observer_.answered(api::dds::kTightenReplyTopic, std::chrono::duration<double>(Clock::now() - received_at).count());
  }
}

void DdsAdapter::ForgetSeqHistory(const std::string& controller_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  inbox_.ForgetSeqHistory(controller_id);
}

void DdsAdapter::Drop(const std::string& reason) {
  if (observer_.dropped) observer_.dropped(reason);
}

void DdsAdapter::Stop() {
  if (stopped_.exchange(true)) return;
  // On failure the receive thread still sees stopped_ within its 1 s wait.
  (void)dds_set_guardcondition(stop_condition_, true);
  if (receiver_.joinable()) receiver_.join();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& dispatcher : dispatchers_) dispatcher.join();
  std::lock_guard<std::mutex> lock(entities_mutex_);
  // At shutdown nothing is left to do about a failed deletion.
  (void)dds_delete(participant_);
  (void)dds_delete(domain_);
  deleted_ = true;
}

DdsStatus DdsAdapter::Describe() {
  DdsStatus status;
  status.domain_id = options_.domain_id;
  std::lock_guard<std::mutex> entities_lock(entities_mutex_);
  if (deleted_) return status;
  dds_publication_matched_status_t publication{};
  dds_subscription_matched_status_t subscription{};
  status.participant_alive = receiving_ && dds_get_publication_matched_status(control_writer_, &publication) == DDS_RETCODE_OK &&
                             dds_get_subscription_matched_status(state_reader_, &subscription) == DDS_RETCODE_OK;
  status.control_subscribers = static_cast<int>(publication.current_count);
  status.state_publishers = static_cast<int>(subscription.current_count);
  std::lock_guard<std::mutex> lock(mutex_);
  status.waiting_measurements = inbox_.waiting();
  return status;
}

}  // namespace drc::server_dds
