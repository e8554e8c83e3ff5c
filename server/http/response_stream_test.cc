// The socket tests of streamed responses (ResponseStream): bytes reach the
// client as they are produced, a client that leaves closes the stream, and
// Stop does not wait for a stream that would go on for ever.
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "server/http/http_application.h"
#include "server/http/http_server.h"

namespace drc::http {
namespace {

using namespace std::chrono_literals;

// Sends "first\n" at once, then "second\n" once Release() was called, then
// ends; or, when endless, a dot every 20 ms for ever.
class ScriptedStream final : public ResponseStream {
 public:
  explicit ScriptedStream(bool endless) : endless_(endless) {}

  std::optional<std::string> Next(std::chrono::milliseconds wait) override {
    if (endless_) {
      std::this_thread::sleep_for(std::min(wait, std::chrono::milliseconds(20)));
      return std::string(".");
    }
    std::unique_lock lock(mutex_);
    if (state_ == 0) {
      state_ = 1;
      return std::string("first\n");
    }
    if (state_ == 1) {
      if (!released_cv_.wait_for(lock, wait, [&] { return released_; })) return std::string();
      state_ = 2;
      return std::string("second\n");
    }
    return std::nullopt;
  }

  void Close() override { ++closes; }

  void Release() {
    {
      std::lock_guard lock(mutex_);
      released_ = true;
    }
    released_cv_.notify_all();
  }

  std::atomic<int> closes{0};

 private:
  const bool endless_;
  std::mutex mutex_;
  std::condition_variable released_cv_;
  bool released_ = false;
  int state_ = 0;
};

struct StreamingServer {
  explicit StreamingServer(std::shared_ptr<ScriptedStream> stream_in)
      : stream(std::move(stream_in)),
        application(
            [] {
              HttpApplicationOptions options;
              options.log_sink = [](std::string_view) {};
              return options;
            }(),
            BearerAuthenticator(), registry),
        server(application, HttpServerOptions{}) {
    EXPECT_TRUE(application.router()
                    .Add("GET", "/stream",
                         [this](const HttpRequest&, const RequestContext&) {
                           HttpResponse response;
                           response.content_type = "text/event-stream";
                           response.stream = stream;
                           return response;
                         })
                    .ok());
    StatusOr<int> started = server.Start("127.0.0.1", 0);
    EXPECT_TRUE(started.ok()) << started.status().ToString();
    port = started.ok() ? *started : 0;
  }

  std::shared_ptr<ScriptedStream> stream;
  MetricsRegistry registry;
  HttpApplication application;
  HttpServer server;
  int port = 0;
};

TEST(ResponseStreamTest, BytesArriveAsTheyAreProducedAndTheEndIsClean) {
  StreamingServer served(std::make_shared<ScriptedStream>(false));
  httplib::Client client("127.0.0.1", served.port);
  client.set_read_timeout(10s);
  std::string received;
  std::atomic<bool> saw_first{false};
  std::string content_type;
  std::thread reader([&] {
    httplib::Result result = client.Get(
        "/stream", httplib::Headers{},
        [&](const httplib::Response& response) {
          content_type = response.get_header_value("Content-Type");
          return true;
        },
        [&](const char* data, size_t length) {
          received.append(data, length);
          if (received == "first\n") saw_first = true;
          return true;
        });
    EXPECT_TRUE(result) << httplib::to_string(result.error());
    if (result) {
      EXPECT_EQ(result->status, 200);
    }
  });
  // "first" reaches the client while the stream still holds back "second".
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (!saw_first && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(5ms);
  EXPECT_TRUE(saw_first.load());
  served.stream->Release();
  reader.join();
  EXPECT_EQ(received, "first\nsecond\n");
  EXPECT_EQ(content_type, "text/event-stream");
  // The releaser runs when httplib is done with the response.
  for (int i = 0; i < 100 && served.stream->closes.load() == 0; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(served.stream->closes.load(), 1);
}

TEST(ResponseStreamTest, AClientThatLeavesClosesTheStream) {
  StreamingServer served(std::make_shared<ScriptedStream>(true));
  {
    httplib::Client client("127.0.0.1", served.port);
    int bytes = 0;
    // The receiver stops after a few dots: httplib then drops the connection.
    client.Get("/stream", [&](const char*, size_t length) {
      bytes += static_cast<int>(length);
      return bytes < 3;
    });
    EXPECT_GE(bytes, 3);
  }
  // The next dot's write fails; the stream is closed and nothing leaks.
  for (int i = 0; i < 300 && served.stream->closes.load() == 0; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(served.stream->closes.load(), 1);
}

TEST(ResponseStreamTest, StopDoesNotWaitForAnEndlessStream) {
  StreamingServer served(std::make_shared<ScriptedStream>(true));
  std::atomic<int> bytes{0};
  std::thread reader([&] {
    httplib::Client client("127.0.0.1", served.port);
    client.set_read_timeout(10s);
    client.Get("/stream", [&](const char*, size_t length) {
      bytes += static_cast<int>(length);
      return true;
    });
  });
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (bytes.load() < 2 && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(5ms);
  ASSERT_GE(bytes.load(), 2);
  const auto start = std::chrono::steady_clock::now();
  served.server.Stop();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 3s);
  reader.join();
}

}  // namespace
}  // namespace drc::http
