#include "clients/dds/dds_control_client.h"

#include <iostream>
#include <optional>

#include "api/dds/dds_entities.h"
#include "api/dds/ros2_codec.h"

namespace drc::dds_client {
namespace {

using Clock = std::chrono::steady_clock;
using api::dds::DdsError;

// Publishes with `publish` and waits on `waitset` for a sample of `reader`
// that `decode_if_answer` turns into an answer, re-publishing every
// `retry_after` until `deadline`. Answers to other requests (late replies
// of earlier ones) are taken and ignored.
template <typename Answer, typename Publish, typename DecodeIfAnswer>
StatusOr<Answer> AwaitAnswer(dds_entity_t waitset, dds_entity_t reader, Publish publish, DecodeIfAnswer decode_if_answer,
                             std::chrono::milliseconds retry_after, std::chrono::milliseconds deadline, int* attempts) {
  const Clock::time_point start = Clock::now();
  const Clock::time_point give_up = start + deadline;
  Clock::time_point next_publication = start;
  *attempts = 0;
  for (;;) {
    const Clock::time_point now = Clock::now();
    if (now >= give_up) {
      return Status(StatusCode::kDeadlineExceeded, "no answer from drcd within " + std::to_string(deadline.count()) +
                                                       " ms (" + std::to_string(*attempts) + " publications)");
    }
    if (now >= next_publication) {
      const dds_return_t rc = publish();
      if (rc < 0) return DdsError("dds_write", rc);
      ++*attempts;
      next_publication = now + retry_after;
    }
    const Clock::time_point wake = std::min(next_publication, give_up);
    const dds_duration_t timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(wake - Clock::now()).count();
    const dds_return_t woken = dds_waitset_wait(waitset, nullptr, 0, timeout > 0 ? timeout : 0);
    if (woken < 0) return DdsError("dds_waitset_wait", woken);
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    for (;;) {
      const dds_return_t taken = dds_take(reader, samples, infos, 8, 8);
      if (taken < 0) return DdsError("dds_take", taken);
      if (taken == 0) break;
      std::optional<Answer> answer;
      for (int i = 0; i < taken && !answer; ++i) {
        if (infos[i].valid_data) answer = decode_if_answer(samples[i]);
      }
      if (const dds_return_t rc = dds_return_loan(reader, samples, taken); rc < 0) return DdsError("dds_return_loan", rc);
      if (answer) return std::move(*answer);
    }
  }
}

}  // namespace

StatusOr<std::unique_ptr<DdsControlClient>> DdsControlClient::Connect(std::uint32_t domain_id, const std::string& config,
                                                                      api::dds::DdsNaming naming) {
  std::unique_ptr<DdsControlClient> client(new DdsControlClient());
  client->naming_ = naming;
  DRC_RETURN_IF_ERROR(client->CreateEntities(domain_id, config));
  return client;
}

Status DdsControlClient::CreateEntities(std::uint32_t domain_id, const std::string& config) {
  StatusOr<dds_entity_t> participant = api::dds::CreateConfiguredParticipant(domain_id, config, &domain_);
  if (!participant.ok()) return participant.status();
  participant_ = *participant;
  StatusOr<api::dds::DrcEndpoints> endpoints =
      api::dds::CreateEndpoints(participant_, api::dds::DrcSide::kPlant, naming_);
  if (!endpoints.ok()) return endpoints.status();
  state_writer_ = endpoints->state;
  control_reader_ = endpoints->control;
  tighten_writer_ = endpoints->tighten_request;
  reply_reader_ = endpoints->tighten_reply;
  control_waitset_ = dds_create_waitset(participant_);
  reply_waitset_ = dds_create_waitset(participant_);
  if (control_waitset_ < 0) return DdsError("dds_create_waitset", control_waitset_);
  if (reply_waitset_ < 0) return DdsError("dds_create_waitset", reply_waitset_);
  const dds_entity_t control_ready = dds_create_readcondition(control_reader_, DDS_ANY_STATE);
  const dds_entity_t reply_ready = dds_create_readcondition(reply_reader_, DDS_ANY_STATE);
  if (control_ready < 0) return DdsError("dds_create_readcondition", control_ready);
  if (reply_ready < 0) return DdsError("dds_create_readcondition", reply_ready);
  if (dds_return_t rc = dds_waitset_attach(control_waitset_, control_ready, 0); rc < 0) {
    return DdsError("dds_waitset_attach", rc);
  }
  if (dds_return_t rc = dds_waitset_attach(reply_waitset_, reply_ready, 0); rc < 0) {
    return DdsError("dds_waitset_attach", rc);
  }
  return Status();
}

DdsControlClient::~DdsControlClient() {
  // Deleting the participant deletes its readers, writers and waitsets; a
  // destructor has nothing left to do about a failure.
  if (participant_ > 0) (void)dds_delete(participant_);
  if (domain_ > 0) (void)dds_delete(domain_);
}

Status DdsControlClient::WaitForServer(std::chrono::milliseconds timeout) {
  const Clock::time_point give_up = Clock::now() + timeout;
  for (;;) {
    dds_publication_matched_status_t state{}, tighten{};
    const dds_return_t rc_state = dds_get_publication_matched_status(state_writer_, &state);
    const dds_return_t rc_tighten = dds_get_publication_matched_status(tighten_writer_, &tighten);
    if (rc_state < 0) return DdsError("dds_get_publication_matched_status", rc_state);
    if (rc_tighten < 0) return DdsError("dds_get_publication_matched_status", rc_tighten);
    if (state.current_count > 0 && tighten.current_count > 0) return Status();
    if (Clock::now() >= give_up) {
      return Status(StatusCode::kDeadlineExceeded,
                    "no drcd subscribed to drc_state within " + std::to_string(timeout.count()) + " ms");
    }
    dds_sleepfor(DDS_MSECS(10));
  }
}

StatusOr<ControlExchange> DdsControlClient::Exchange(const std::string& controller_id, std::uint64_t seq,
                                                     const api::Vector& x, std::chrono::milliseconds retry_after,
                                                     std::chrono::milliseconds deadline) {
  const api::dds::StateMeasurementValues measurement{controller_id, seq, x};
  DRC_RETURN_IF_ERROR(api::dds::CheckSequenceBounds(measurement));
  const drc_StateMeasurement sample = measurement.View();
  const drc_msg_dds__StateMeasurement_ ros2_sample = api::dds::ToRos2Sample(sample);
  const void* published = ros2() ? static_cast<const void*>(&ros2_sample) : &sample;
  const Clock::time_point start = Clock::now();
  ControlExchange exchange;
  StatusOr<api::dds::ControlActionValues> action = AwaitAnswer<api::dds::ControlActionValues>(
      control_waitset_, control_reader_, [&] { return dds_write(state_writer_, published); },
      [&](const void* received) -> std::optional<api::dds::ControlActionValues> {
        // Under ROS 2's naming every controller's answers share one topic
        // instance: those of other controllers are skipped here.
        api::dds::ControlActionValues candidate =
            ros2() ? api::dds::DecodeRos2ControlAction(*static_cast<const drc_msg_dds__ControlAction_*>(received))
                   : api::dds::DecodeControlAction(*static_cast<const drc_ControlAction*>(received));
        if (candidate.controller_id != controller_id || candidate.seq != seq) return std::nullopt;
        return candidate;
      },
      retry_after, deadline, &exchange.attempts);
  if (!action.ok()) return action.status();
  exchange.action = std::move(*action);
  exchange.round_trip_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return exchange;
}

StatusOr<api::dds::TightenReplyValues> DdsControlClient::Tighten(const api::TightenRequest& request,
                                                               const std::string& client_id, std::uint64_t request_id,
                                                               std::chrono::milliseconds retry_after,
                                                               std::chrono::milliseconds deadline) {
  StatusOr<api::dds::TightenRequestValues> values = api::dds::EncodeTightenRequest(request, client_id, request_id);
  if (!values.ok()) return values.status();
  const drc_TightenRequest sample = values->View();
  const drc_msg_dds__TightenRequest_ ros2_sample = api::dds::ToRos2Sample(sample);
  const void* published = ros2() ? static_cast<const void*>(&ros2_sample) : &sample;
  int attempts = 0;
  StatusOr<api::dds::TightenReplyValues> reply = AwaitAnswer<api::dds::TightenReplyValues>(
      reply_waitset_, reply_reader_, [&] { return dds_write(tighten_writer_, published); },
      [&](const void* received) -> std::optional<api::dds::TightenReplyValues> {
        api::dds::TightenReplyValues candidate =
            ros2() ? api::dds::DecodeRos2TightenReply(*static_cast<const drc_msg_dds__TightenReply_*>(received))
                   : api::dds::DecodeTightenReply(*static_cast<const drc_TightenReply*>(received));
        if (candidate.client_id != client_id || candidate.request_id != request_id) return std::nullopt;
        return candidate;
      },
      retry_after, deadline, &attempts);
  // The request is answered: unregister its instance so that neither side
  // keeps it. A failure is reported only when there is no reply to return.
  // ROS 2's keyless topic has one instance, which stays registered.
  if (ros2()) return reply;
  const dds_return_t unregistered = dds_unregister_instance(tighten_writer_, &sample);
  if (unregistered < 0 && reply.ok()) {
    std::cerr << "drc-dds: dds_unregister_instance: " << dds_strretcode(unregistered) << "\n";
  }
  return reply;
}

}  // namespace drc::dds_client
