#include "server/dds/measurement_inbox.h"

#include <limits>

#include <gmock/gmock.h>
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

// Controller `id`'s measurement `seq` offered, taken and answered.
void Solve(MeasurementInbox& inbox, const std::string& id, std::uint64_t seq, double u) {
  api::dds::ControlActionValues unused;
  ASSERT_EQ(inbox.Offer(Measurement(id, seq), &unused), Admission::kQueued);
  std::optional<PendingMeasurement> taken = inbox.TakeNext();
  ASSERT_TRUE(taken.has_value());
  ASSERT_EQ(taken->measurement.seq, seq);
  inbox.Finish(Answer(id, seq, u), Remember::kAnswer);
}

constexpr std::uint64_t kHighestSeq = std::numeric_limits<std::uint64_t>::max();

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

TEST(MeasurementInboxTest, AStaleMeasurementGetsAStaleAnswerNamingTheNewerSeq) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues answer;
  Solve(inbox, "a", kHighestSeq, 1.0);  // a hostile participant's seq 2^64-1 is answered...
  // ...and the plant's next one is told so, not dropped in silence.
  EXPECT_EQ(inbox.Offer(Measurement("a", 12), &answer), Admission::kStale);
  EXPECT_EQ(answer.controller_id, "a");
  EXPECT_EQ(answer.seq, 12u);
  EXPECT_EQ(answer.status, "stale");
  EXPECT_TRUE(answer.u.empty());
  EXPECT_EQ(answer.error_field, "/seq");
  EXPECT_THAT(answer.error_message, ::testing::HasSubstr("older than seq 18446744073709551615"));
  EXPECT_FALSE(inbox.TakeNext().has_value()) << "a stale measurement is not solved";
}

TEST(MeasurementInboxTest, OlderThanTheRunningOrWaitingSeqIsStaleAndTheSameSeqIsInFlight) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues answer;
  ASSERT_EQ(inbox.Offer(Measurement("a", 10), &answer), Admission::kQueued);
  ASSERT_TRUE(inbox.TakeNext().has_value());  // 10 runs
  EXPECT_EQ(inbox.Offer(Measurement("a", 10), &answer), Admission::kInFlight);
  EXPECT_EQ(inbox.Offer(Measurement("a", 9), &answer), Admission::kStale);
  EXPECT_THAT(answer.error_message, ::testing::HasSubstr("older than seq 10, being solved"));
  ASSERT_EQ(inbox.Offer(Measurement("a", 20), &answer), Admission::kQueued);
  EXPECT_EQ(inbox.Offer(Measurement("a", 20), &answer), Admission::kInFlight);
  EXPECT_EQ(inbox.Offer(Measurement("a", 15), &answer), Admission::kStale);
  EXPECT_THAT(answer.error_message, ::testing::HasSubstr("older than seq 20, waiting"));
  EXPECT_EQ(inbox.waiting(), 1u);
  inbox.Finish(Answer("a", 10, 0.5), Remember::kAnswer);
  std::optional<PendingMeasurement> next = inbox.TakeNext();
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->measurement.seq, 20u);
}

TEST(MeasurementInboxTest, AResetClearsTheSeqHistoryAndAPlantMayStartAtZero) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues answer;
  Solve(inbox, "a", kHighestSeq, 1.0);
  ASSERT_EQ(inbox.Offer(Measurement("a", 0), &answer), Admission::kStale);
  inbox.ForgetSeqHistory("a");
  inbox.ForgetSeqHistory("never-seen");  // nothing to forget
  Solve(inbox, "a", 0, 2.0);
  EXPECT_EQ(inbox.Offer(Measurement("a", 0), &answer), Admission::kRepeat);
  EXPECT_EQ(answer.u, std::vector<double>{2.0});
  EXPECT_EQ(inbox.Offer(Measurement("a", 1), &answer), Admission::kQueued);
}

TEST(MeasurementInboxTest, AResetDuringASolveForgetsThatSolveAndFreesTheWaitingOrder) {
  MeasurementInbox inbox;
  api::dds::ControlActionValues answer;
  ASSERT_EQ(inbox.Offer(Measurement("a", 500), &answer), Admission::kQueued);
  ASSERT_TRUE(inbox.TakeNext().has_value());  // 500 runs
  ASSERT_EQ(inbox.Offer(Measurement("a", 900), &answer), Admission::kQueued);  // 900 waits
  inbox.ForgetSeqHistory("a");
  // Neither the running 500 nor the waiting 900 orders the plant's seq 0.
  EXPECT_EQ(inbox.Offer(Measurement("a", 0), &answer), Admission::kReplaced);
  inbox.Finish(Answer("a", 500, 1.0), Remember::kAnswer);  // the pre-reset solve ends
  std::optional<PendingMeasurement> next = inbox.TakeNext();
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->measurement.seq, 0u);
  inbox.Finish(Answer("a", 0, 3.0), Remember::kAnswer);
  // 500 was not remembered as the answer of this controller: seq 1 follows 0.
  EXPECT_EQ(inbox.Offer(Measurement("a", 1), &answer), Admission::kQueued);
  EXPECT_EQ(inbox.Offer(Measurement("a", 0), &answer), Admission::kRepeat);
}

}  // namespace
}  // namespace drc::server_dds
