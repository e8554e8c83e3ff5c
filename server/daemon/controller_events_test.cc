#include "server/daemon/controller_events.h"

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::daemon {
namespace {

using json = nlohmann::json;
using ::testing::ElementsAre;
using namespace std::chrono_literals;

// One parsed server-sent event.
struct Event {
  std::string name;
  std::string id;
  json data;
};

// Splits `text` (whole events only) into events; comments become name ":".
std::vector<Event> Parse(const std::string& text) {
  std::vector<Event> events;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = text.find("\n\n", start);
    EXPECT_NE(end, std::string::npos) << "an event without its blank line: " << text.substr(start);
    if (end == std::string::npos) break;
    const std::string block = text.substr(start, end - start);
    Event event;
    size_t line_start = 0;
    while (line_start <= block.size()) {
      size_t line_end = block.find('\n', line_start);
      if (line_end == std::string::npos) line_end = block.size();
      const std::string line = block.substr(line_start, line_end - line_start);
      if (line.rfind("event: ", 0) == 0) event.name = line.substr(7);
      if (line.rfind("id: ", 0) == 0) event.id = line.substr(4);
      if (line.rfind("data: ", 0) == 0) event.data = json::parse(line.substr(6));
      if (line.rfind(":", 0) == 0) event.name = std::string(1, ':');
      line_start = line_end + 1;
    }
    events.push_back(event);
    start = end + 2;
  }
  return events;
}

// Everything the stream has now (it waits at most `wait` once more).
std::vector<Event> Drain(http::ResponseStream& stream, std::chrono::milliseconds wait = 20ms) {
  std::string text;
  for (;;) {
    std::optional<std::string> piece = stream.Next(wait);
    if (!piece.has_value() || piece->empty()) break;
    text += *piece;
  }
  return Parse(text);
}

std::vector<std::string> Names(const std::vector<Event>& events) {
  std::vector<std::string> names;
  for (const Event& event : events) names.push_back(event.name);
  return names;
}

json Step(int k) { return json{{"step", k}, {"u", {0.5 * k}}, {"status", "optimal"}}; }

TEST(ServerSentEventTest, FormatIsNameIdAndOneDataLine) {
  EXPECT_EQ(FormatServerSentEvent("step", json{{"a", 1}}, 7), "event: step\nid: 7\ndata: {\"a\":1}\n\n");
  EXPECT_EQ(FormatServerSentEvent("deleted", json{{"id", "c"}}), "event: deleted\ndata: {\"id\":\"c\"}\n\n");
  // A newline inside a string stays escaped: the data is one line.
  EXPECT_EQ(FormatServerSentEvent("x", json{{"t", "a\nb"}}), "event: x\ndata: {\"t\":\"a\\nb\"}\n\n");
}

TEST(ControllerEventHubTest, OpenSendsTheSnapshotThenReplaysThenFollows) {
  ControllerEventHub hub;
  hub.PublishStep("c", json{10, 0}, Step(0));
  hub.PublishStep("c", json{9, 1}, Step(1));
  hub.PublishStep("other", json{1, 1}, Step(0));
  StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open("c", json{{"id", "c"}, {"step", 2}});
  ASSERT_TRUE(stream.ok()) << stream.status().message();
  std::vector<Event> events = Drain(**stream);
  ASSERT_THAT(Names(events), ElementsAre("controller", "step", "step"));
  EXPECT_EQ(events[0].data["step"], 2);
  EXPECT_EQ(events[1].id, "0");
  EXPECT_EQ(events[1].data["x"], json({10, 0}));
  EXPECT_EQ(events[2].id, "1");
  EXPECT_EQ(events[2].data["u"], json({0.5}));

  hub.PublishStep("c", json{8, 2}, Step(2));
  events = Drain(**stream);
  ASSERT_THAT(Names(events), ElementsAre("step"));
  EXPECT_EQ(events[0].data["x"], json({8, 2}));
}

TEST(ControllerEventHubTest, AResetStartsTheTrajectoryOver) {
  ControllerEventHub hub;
  StatusOr<std::shared_ptr<http::ResponseStream>> watching = hub.Open("c", json{{"step", 0}});
  ASSERT_TRUE(watching.ok());
  hub.PublishStep("c", json{1}, Step(0));
  hub.PublishStep("c", json{2}, Step(1));
  EXPECT_THAT(Names(Drain(**watching)), ElementsAre("controller", "step", "step"));
  hub.PublishReset("c", json{{"step", 0}});
  hub.PublishStep("c", json{3}, Step(0));
  // A reader that was there sees the reset, then the new trajectory.
  EXPECT_THAT(Names(Drain(**watching)), ElementsAre("reset", "step"));
  // A new reader replays only the steps after the reset.
  StatusOr<std::shared_ptr<http::ResponseStream>> late = hub.Open("c", json{{"step", 1}});
  ASSERT_TRUE(late.ok());
  std::vector<Event> events = Drain(**late);
  ASSERT_THAT(Names(events), ElementsAre("controller", "step"));
  EXPECT_EQ(events[1].data["x"], json({3}));
}

TEST(ControllerEventHubTest, ASlowReaderSkipsWhatWasEvictedAndIsToldHowMuch) {
  ControllerEventHubOptions options;
  options.buffered_events = 4;
  ControllerEventHub hub(options);
  StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open("c", json::object());
  ASSERT_TRUE(stream.ok());
  ASSERT_THAT(Names(Drain(**stream)), ElementsAre("controller"));
  for (int k = 0; k < 10; ++k) hub.PublishStep("c", json{k}, Step(k));
  std::vector<Event> events = Drain(**stream);
  // Steps 0..5 were evicted before the reader came back; 6..9 remain.
  ASSERT_THAT(Names(events), ElementsAre("dropped", "step", "step", "step", "step"));
  EXPECT_EQ(events[0].data["missed"], 6);
  EXPECT_EQ(events[1].id, "6");
  EXPECT_EQ(events[4].id, "9");
}

TEST(ControllerEventHubTest, PublishingNeverWaitsAndTheBuffersStayBounded) {
  ControllerEventHubOptions options;
  options.buffered_bytes_per_controller = 64 << 10;
  options.buffered_bytes_total = 96 << 10;
  ControllerEventHub hub(options);
  // Two readers that never read: the publisher goes on regardless.
  StatusOr<std::shared_ptr<http::ResponseStream>> first = hub.Open("a", json::object());
  StatusOr<std::shared_ptr<http::ResponseStream>> second = hub.Open("b", json::object());
  ASSERT_TRUE(first.ok() && second.ok());
  const json big_plan = json(std::vector<double>(500, 1.25));
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 5000; ++k) {
    json step = Step(k);
    step["predicted_nominal"] = big_plan;
    hub.PublishStep(k % 2 == 0 ? "a" : "b", json{k}, step);
    ASSERT_LE(hub.buffered_bytes(), options.buffered_bytes_total + 8192) << "after step " << k;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
  std::vector<Event> events = Drain(**first);
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events[1].name, "dropped");
  // The newest step of "a" is always kept.
  EXPECT_EQ(events.back().id, "4998");
}

TEST(ControllerEventHubTest, DeleteEndsTheStreamAndReleasesTheBuffer) {
  ControllerEventHub hub;
  StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open("c", json::object());
  ASSERT_TRUE(stream.ok());
  hub.PublishStep("c", json{1}, Step(0));
  hub.PublishDeleted("c");
  std::string text;
  std::optional<std::string> piece;
  int pulls = 0;
  while ((piece = (*stream)->Next(10ms)).has_value() && ++pulls < 10) text += *piece;
  EXPECT_FALSE(piece.has_value()) << "the stream did not end";
  // The unread step went with the controller; the reader learns of the delete.
  EXPECT_THAT(Names(Parse(text)), ElementsAre("controller", "deleted"));
  EXPECT_EQ(hub.buffered_bytes(), 0u);
}

TEST(ControllerEventHubTest, StreamsAreBoundedAndClosingOneFreesItsPlace) {
  ControllerEventHubOptions options;
  options.max_streams = 2;
  ControllerEventHub hub(options);
  StatusOr<std::shared_ptr<http::ResponseStream>> first = hub.Open("c", json::object());
  StatusOr<std::shared_ptr<http::ResponseStream>> second = hub.Open("d", json::object());
  ASSERT_TRUE(first.ok() && second.ok());
  StatusOr<std::shared_ptr<http::ResponseStream>> third = hub.Open("c", json::object());
  ASSERT_FALSE(third.ok());
  EXPECT_EQ(third.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(hub.open_streams(), 2);
  (*first)->Close();
  (*first)->Close();  // once only
  EXPECT_EQ(hub.open_streams(), 1);
  EXPECT_TRUE(hub.Open("c", json::object()).ok());
  second->reset();  // dropping a stream closes it too
  EXPECT_EQ(hub.open_streams(), 0);
}

TEST(ControllerEventHubTest, AnIdleStreamSendsKeepalives) {
  ControllerEventHubOptions options;
  options.keepalive = 30ms;
  ControllerEventHub hub(options);
  StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open("c", json::object());
  ASSERT_TRUE(stream.ok());
  ASSERT_THAT(Names(Drain(**stream, 1ms)), ElementsAre("controller"));
  std::optional<std::string> piece = (*stream)->Next(1ms);
  ASSERT_TRUE(piece.has_value());
  EXPECT_EQ(*piece, "");  // too early for a keepalive
  std::this_thread::sleep_for(40ms);
  piece = (*stream)->Next(1ms);
  ASSERT_TRUE(piece.has_value());
  EXPECT_EQ(*piece, ": keepalive\n\n");
}

TEST(ControllerEventHubTest, AWaitingReaderWakesForAStep) {
  ControllerEventHub hub;
  StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open("c", json::object());
  ASSERT_TRUE(stream.ok());
  ASSERT_THAT(Names(Drain(**stream, 1ms)), ElementsAre("controller"));
  std::thread publisher([&hub] {
    std::this_thread::sleep_for(50ms);
    hub.PublishStep("c", json{4}, Step(0));
  });
  const auto start = std::chrono::steady_clock::now();
  std::optional<std::string> piece = (*stream)->Next(5s);
  const auto waited = std::chrono::steady_clock::now() - start;
  publisher.join();
  ASSERT_TRUE(piece.has_value());
  EXPECT_THAT(Names(Parse(*piece)), ElementsAre("step"));
  EXPECT_LT(waited, 4s);
}

}  // namespace
}  // namespace drc::daemon
