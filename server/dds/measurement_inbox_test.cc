#include "server/dds/measurement_inbox.h"

#include <gtest/gtest.h>

namespace drc::server_dds {
namespace {

PendingMeasurement Measurement(const std::string& id, std::uint64_t seq) {
  return PendingMeasurement{api::dds::StateMeasurementValues{id, seq, {static_cast<double>(seq)}},
                            std::chrono::steady_clock::now()};
}

api::dds::ControlActionValues Answer(const std::string& id, std::uint64_t seq, double u) {
  api::dds::ControlActionValues answer;
  answer.controller_id = id;
  answer.seq = seq;
  answer.u = {u};
  answer.status = "optimal";
  return answer;
}

TEST(MeasurementInboxTest, OneControllerIsSolvedOneAtATimeInSeqOrder) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues repeat;
  EXPECT_EQ(inbox.Offer(Measurement("a", 1), &repeat), Admission::kQueued);
  std::optional<PendingMeasurement> first = inbox.TakeNext();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->measurement.seq, 1u);
  EXPECT_EQ(inbox.Offer(Measurement("a", 2), &repeat), Admission::kQueued);
  EXPECT_FALSE(inbox.TakeNext().has_value()) << "a is busy with seq 1";
  inbox.Finish(Answer("a", 1, -1.5), Remember::kAnswer);
  std::optional<PendingMeasurement> second = inbox.TakeNext();
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->measurement.seq, 2u);
  EXPECT_EQ(inbox.waiting(), 0u);
}

TEST(MeasurementInboxTest, NewerReplacesWaitingAndOlderIsStale) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues repeat;
  EXPECT_EQ(inbox.Offer(Measurement("a", 5), &repeat), Admission::kQueued);
  EXPECT_EQ(inbox.Offer(Measurement("a", 7), &repeat), Admission::kReplaced);
  EXPECT_EQ(inbox.Offer(Measurement("a", 6), &repeat), Admission::kStale);
  EXPECT_EQ(inbox.waiting(), 1u);
  std::optional<PendingMeasurement> taken = inbox.TakeNext();
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(taken->measurement.seq, 7u);
  inbox.Finish(Answer("a", 7, 0.25), Remember::kAnswer);
  EXPECT_EQ(inbox.Offer(Measurement("a", 3), &repeat), Admission::kStale);
  EXPECT_FALSE(inbox.TakeNext().has_value());
}

TEST(MeasurementInboxTest, TheAnsweredSeqAgainGetsTheSameAnswer) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues repeat;
  ASSERT_EQ(inbox.Offer(Measurement("a", 4), &repeat), Admission::kQueued);
  ASSERT_TRUE(inbox.TakeNext().has_value());
  inbox.Finish(Answer("a", 4, -0.75), Remember::kAnswer);
  EXPECT_EQ(inbox.Offer(Measurement("a", 4), &repeat), Admission::kRepeat);
  EXPECT_EQ(repeat.seq, 4u);
  EXPECT_EQ(repeat.u, std::vector<double>{-0.75});
  EXPECT_FALSE(inbox.TakeNext().has_value());
}

TEST(MeasurementInboxTest, ControllersAreServedInArrivalOrderAndIndependently) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues repeat;
  ASSERT_EQ(inbox.Offer(Measurement("b", 1), &repeat), Admission::kQueued);
  ASSERT_EQ(inbox.Offer(Measurement("a", 1), &repeat), Admission::kQueued);
  std::optional<PendingMeasurement> first = inbox.TakeNext();
  std::optional<PendingMeasurement> second = inbox.TakeNext();
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->measurement.controller_id, "b");
  EXPECT_EQ(second->measurement.controller_id, "a");
}

TEST(MeasurementInboxTest, AnUnknownControllerIsForgottenAndTheLeastRecentIdleOneMakesRoom) {
  MeasurementInbox inbox(2);
  api::dds::ControlActionValues repeat;
  ASSERT_EQ(inbox.Offer(Measurement("a", 1), &repeat), Admission::kQueued);
  ASSERT_EQ(inbox.Offer(Measurement("b", 1), &repeat), Admission::kQueued);
  EXPECT_EQ(inbox.Offer(Measurement("c", 1), &repeat), Admission::kOverload) << "a and b both wait";
  std::optional<PendingMeasurement> a = inbox.TakeNext();
  ASSERT_TRUE(a.has_value());
  inbox.Finish(Answer("a", 1, 0), Remember::kForget);  // not a controller
  EXPECT_EQ(inbox.Offer(Measurement("c", 1), &repeat), Admission::kQueued);
  // b and c answered: both idle, b the less recent; d takes b's place.
  std::optional<PendingMeasurement> b = inbox.TakeNext();
  std::optional<PendingMeasurement> c = inbox.TakeNext();
  ASSERT_TRUE(b && c);
  inbox.Finish(Answer("b", 1, 0), Remember::kAnswer);
  inbox.Finish(Answer("c", 1, 0), Remember::kAnswer);
  EXPECT_EQ(inbox.Offer(Measurement("d", 1), &repeat), Admission::kQueued);
  EXPECT_EQ(inbox.Offer(Measurement("c", 1), &repeat), Admission::kRepeat) << "c was kept";
  // b was forgotten: its seq 1 is new again, and c (idle) makes room for it.
  EXPECT_EQ(inbox.Offer(Measurement("b", 1), &repeat), Admission::kQueued);
  // Now b and d both wait: nothing is idle.
  EXPECT_EQ(inbox.Offer(Measurement("c", 1), &repeat), Admission::kOverload);
}

TEST(MeasurementInboxTest, ATemporaryFailureIsNotTheAnswerToItsSeq) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues repeat;
  ASSERT_EQ(inbox.Offer(Measurement("a", 3), &repeat), Admission::kQueued);
  ASSERT_TRUE(inbox.TakeNext().has_value());
  api::dds::ControlActionValues deadline = Answer("a", 3, 0);
  deadline.u.clear();
  deadline.status = "deadline_exceeded";
  inbox.Finish(deadline, Remember::kNothing);
  // The republished seq 3 is solved again, not answered with the failure.
  EXPECT_EQ(inbox.Offer(Measurement("a", 3), &repeat), Admission::kQueued);
  ASSERT_TRUE(inbox.TakeNext().has_value());
}

}  // namespace
}  // namespace drc::server_dds
