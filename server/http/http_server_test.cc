// The socket tests of HttpServer: 127.0.0.1 (and 127.0.0.2 as a second
// client address), ephemeral ports, httplib::Client and raw sockets for what
// no well-behaved client sends. Everything else about requests is tested
// without sockets in http_application_test.cc and request_head_test.cc.
#include "server/http/http_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/http/problem.h"

namespace drc::http {
namespace {

using json = nlohmann::json;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr size_t kLimit = 64 * 1024;


// A connected TCP socket to 127.0.0.1:port from `source` (any port), with
// a receive timeout; closed on destruction.
class RawConnection {
 public:
  RawConnection(int port, const char* source = "127.0.0.1", std::chrono::milliseconds receive_timeout = 3000ms) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in local{};
    local.sin_family = AF_INET;
    inet_pton(AF_INET, source, &local.sin_addr);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local);
    sockaddr_in server{};
    server.sin_family = AF_INET;
    server.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &server.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&server), sizeof server) == 0;
    timeval timeout{static_cast<time_t>(receive_timeout.count() / 1000),
                    static_cast<suseconds_t>((receive_timeout.count() % 1000) * 1000)};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~RawConnection() { ::close(fd_); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
  bool Send(std::string_view bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
  }
  // Everything until the server closes; `closed` tells whether it did
  // (false: the receive timed out or failed first).
  std::string ReadUntilClosed(bool* closed = nullptr) {
    std::string received;
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) {
        if (closed != nullptr) *closed = n == 0;
        return received;
      }
      received.append(buffer, static_cast<size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

int StatusOf(const std::string& response) {
  if (response.rfind("HTTP/1.1 ", 0) != 0 || response.size() < 12) return 0;
  return std::stoi(response.substr(9, 3));
}

std::string HeaderOf(const std::string& response, const std::string& name) {
  const std::string key = "\r\n" + name + ": ";
  const size_t at = response.find(key);
  if (at == std::string::npos) return "<absent>";
  const size_t start = at + key.size();
  return response.substr(start, response.find("\r\n", start) - start);
}

json BodyOf(const std::string& response) {
  const size_t at = response.find("\r\n\r\n");
  if (at == std::string::npos) return json();
  return json::parse(response.substr(at + 4), nullptr, /*allow_exceptions=*/false);
}

// Threads of this process (for the bounded-threads checks).
size_t ProcessThreads() {
  size_t count = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/task")) ++count;
  return count;
}

// An application with POST /v1/echo and quiet logs.
struct EchoApplication {
  explicit EchoApplication(size_t max_body_bytes)
      : application(
            [&] {
              HttpApplicationOptions options;
              options.max_body_bytes = max_body_bytes;
              options.log_sink = [](std::string_view) {};
              return options;
            }(),
            BearerAuthenticator(), registry) {
    EXPECT_TRUE(application.router()
                    .Add(
                        "POST", "/v1/echo",
                        [](const HttpRequest&, const RequestContext& context) {
                          return JsonResponse(200, {{"echo", *context.json_body}});
                        },
                        {.requires_auth = true, .json_body = true})
                    .ok());
  }

  MetricsRegistry registry;
  HttpApplication application;
};

// The EchoApplication served on 127.0.0.1, an ephemeral port.
struct ServedApplication : EchoApplication {
  explicit ServedApplication(HttpServerOptions server_options = {}, size_t max_body_bytes = 64 * 1024)
      : EchoApplication(max_body_bytes), server(application, server_options) {
    StatusOr<int> started = server.Start("127.0.0.1", 0);
    EXPECT_TRUE(started.ok()) << started.status().ToString();
    port = started.ok() ? *started : 0;
  }

  HttpServer server;
  int port = 0;
};

const char kEcho[] =
    "POST /v1/echo HTTP/1.1\r\nHost: a\r\nContent-Type: application/json\r\nContent-Length: 7\r\n\r\n{\"a\":1}";


TEST(HttpServerTest, RoundTripOversizedBodyAndPromptStop) {
  EchoApplication echo(kLimit);
  HttpApplication& application = echo.application;
  MetricsRegistry& registry = echo.registry;

  HttpServerOptions server_options;
  server_options.threads = 2;
  server_options.read_timeout = std::chrono::seconds(5);
  server_options.write_timeout = std::chrono::seconds(5);
  HttpServer server(application, server_options);

  // Without tokens a non-loopback address is refused before binding.
  StatusOr<int> refused = server.Start("0.0.0.0", 0);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);

  StatusOr<int> port = server.Start("127.0.0.1", 0);
  ASSERT_TRUE(port.ok()) << port.status().ToString();
  ASSERT_GT(*port, 0);
  EXPECT_EQ(server.port(), *port);
  EXPECT_FALSE(server.Start("127.0.0.1", 0).ok());  // already started

  httplib::Client client("127.0.0.1", *port);
  client.set_tcp_nodelay(true);
  client.set_connection_timeout(std::chrono::seconds(2));
  client.set_read_timeout(std::chrono::seconds(5));
  client.set_write_timeout(std::chrono::seconds(5));

  // A round trip (the best of three, so that a busy machine does not make
  // the latency check flaky).
  auto best_round_trip = std::chrono::steady_clock::duration::max();
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto round_trip_start = std::chrono::steady_clock::now();
    httplib::Result echoed = client.Post("/v1/echo", R"({"x":[1,2,3]})", "application/json");
    best_round_trip = std::min(best_round_trip, std::chrono::steady_clock::now() - round_trip_start);
    ASSERT_TRUE(echoed) << httplib::to_string(echoed.error());
    EXPECT_EQ(echoed->status, 200);
    EXPECT_EQ(echoed->get_header_value("Content-Type"), "application/json");
    EXPECT_EQ(json::parse(echoed->body), json::parse(R"({"echo":{"x":[1,2,3]}})"));
    EXPECT_FALSE(echoed->get_header_value("X-Request-Id").empty());
  }
  // TCP_NODELAY on both ends: no delayed-ACK stall (~40-90 ms) on loopback.
  EXPECT_LT(best_round_trip, std::chrono::milliseconds(40));

  // The application's own problems pass through unchanged.
  httplib::Result missing = client.Get("/v1/nothing");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(missing->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_EQ(json::parse(missing->body)["type"], "urn:drc:problem:not-found");

  // An oversized body: refused by httplib from Content-Length, answered with
  // the contract's 413 problem.
  // (Built in place: GCC 12 -Wrestrict misfires on "[" + std::string + "]".)
  std::string big(kLimit + 100, ' ');
  big.front() = '[';
  big.back() = ']';
  httplib::Result too_large = client.Post("/v1/echo", big, "application/json");
  ASSERT_TRUE(too_large) << httplib::to_string(too_large.error());
  EXPECT_EQ(too_large->status, 413);
  EXPECT_EQ(too_large->get_header_value("Content-Type"), "application/problem+json");
  json problem = json::parse(too_large->body);
  EXPECT_EQ(problem["type"], "urn:drc:problem:payload-too-large");
  EXPECT_EQ(problem["status"], 413);
  EXPECT_EQ(problem["detail"], "JSON text of " + std::to_string(big.size()) +
                                   " bytes exceeds the limit of " + std::to_string(kLimit) +
                                   " bytes");
  EXPECT_FALSE(problem["instance"].get<std::string>().empty());
  EXPECT_THAT(registry.RenderPrometheusText(),
              HasSubstr(R"(drcd_http_requests_total{route="unmatched",method="POST",code="413"} 1)"));

  // The same without Content-Length (chunked transfer encoding), which
  // httplib 0.11's payload limit does not cover.
  size_t chunks_sent = 0;
  httplib::Result chunked = client.Post(
      "/v1/echo",
      [&chunks_sent, &big](size_t, httplib::DataSink& sink) {
        if (chunks_sent * 4096 >= big.size()) {
          sink.done();
          return true;
        }
        sink.write(big.data() + chunks_sent * 4096, std::min<size_t>(4096, big.size() - chunks_sent * 4096));
        ++chunks_sent;
        return true;
      },
      "application/json");
  ASSERT_TRUE(chunked) << httplib::to_string(chunked.error());
  EXPECT_EQ(chunked->status, 413) << chunked->body;
  EXPECT_EQ(json::parse(chunked->body)["type"], "urn:drc:problem:payload-too-large");
  // The server stopped reading at the limit instead of buffering it all.
  EXPECT_EQ(json::parse(chunked->body)["detail"],
            "the chunked body exceeds the limit of " + std::to_string(kLimit) + " bytes");

  // The server still serves afterwards.
  httplib::Result health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);

  // Stop returns promptly even with the client's keep-alive connection open.
  std::future<void> stopped = std::async(std::launch::async, [&server] { server.Stop(); });
  ASSERT_EQ(stopped.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_EQ(server.port(), 0);
  httplib::Client after("127.0.0.1", *port);
  after.set_connection_timeout(std::chrono::seconds(1));
  EXPECT_FALSE(after.Get("/healthz"));
}

TEST(HttpServerGuardTest, SmugglingShapesAndOversizedHeadsAreRefusedAtOnceAndClosed) {
  ServedApplication served;
  ASSERT_GT(served.port, 0);
  struct Case {
    std::string request;
    int status;
    std::string type;
  };
  const std::string long_target(9000, 'a');
  const std::vector<Case> cases = {
      {"POST /v1/echo HTTP/1.1\r\nContent-Length: 7\r\nContent-Length: 8\r\n\r\n{\"a\":1}", 400,
       "urn:drc:problem:malformed-request"},
      {"POST /v1/echo HTTP/1.1\r\nContent-Length: 7\r\nContent-Length: 7\r\n\r\n{\"a\":1}", 400,
       "urn:drc:problem:malformed-request"},
      {"POST /v1/echo HTTP/1.1\r\nTransfer-Encoding: chunked\r\nContent-Length: 7\r\n\r\n7\r\n{\"a\":1}\r\n0\r\n\r\n",
       400, "urn:drc:problem:malformed-request"},
      {"POST /v1/echo HTTP/1.1\r\nTransfer-Encoding: gzip\r\n\r\n", 400, "urn:drc:problem:malformed-request"},
      {"GET /healthz HTTP/1.1\r\nTE: gzip\r\n\r\n", 400, "urn:drc:problem:malformed-request"},
      // Answered from the head, before any body byte arrives (httplib
      // itself would drain for up to its 10 s read timeout first).
      {"POST /v1/echo HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 99999999999\r\n\r\n", 413,
       "urn:drc:problem:payload-too-large"},
      {"GET /" + long_target + " HTTP/1.1\r\n\r\n", 414, "urn:drc:problem:uri-too-long"},
      {"GET /healthz HTTP/1.1\r\nX-Long: " + long_target + "\r\n\r\n", 431,
       "urn:drc:problem:header-fields-too-large"},
      {"TRACE /healthz HTTP/1.1\r\n\r\n", 405, "urn:drc:problem:method-not-allowed"},
      {"CONNECT example.org:443 HTTP/1.1\r\nHost: example.org:443\r\n\r\n", 405,
       "urn:drc:problem:method-not-allowed"},
  };
  for (const Case& c : cases) {
    RawConnection connection(served.port);
    ASSERT_TRUE(connection.connected());
    ASSERT_TRUE(connection.Send(c.request));
    const auto sent_at = std::chrono::steady_clock::now();
    bool closed = false;
    const std::string response = connection.ReadUntilClosed(&closed);
    const std::string shown = c.request.substr(0, 80);
    EXPECT_EQ(StatusOf(response), c.status) << shown << "\n" << response;
    EXPECT_EQ(HeaderOf(response, "Content-Type"), "application/problem+json") << shown;
    EXPECT_EQ(BodyOf(response)["type"], c.type) << shown;
    EXPECT_EQ(BodyOf(response)["status"], c.status) << shown;
    EXPECT_EQ(HeaderOf(response, "Connection"), "close") << shown;
    EXPECT_TRUE(closed) << "the server did not close the connection after: " << shown;
    // The receive timeout is 3 s, so this also shows nothing waited for it.
    EXPECT_LT(std::chrono::steady_clock::now() - sent_at, 3s) << shown;
  }

  RawConnection trace(served.port);
  ASSERT_TRUE(trace.Send("TRACE /healthz HTTP/1.1\r\n\r\n"));
  EXPECT_EQ(HeaderOf(trace.ReadUntilClosed(), "Allow"), "GET");
  RawConnection huge(served.port);
  ASSERT_TRUE(huge.Send("POST /v1/echo HTTP/1.1\r\nContent-Length: 99999999999\r\n\r\n{\"a\":"));
  EXPECT_EQ(BodyOf(huge.ReadUntilClosed())["detail"], "JSON text of 99999999999 bytes exceeds the limit of 65536 bytes");

  // Well-formed pipelined requests on one connection are all answered.
  RawConnection pipelined(served.port);
  ASSERT_TRUE(pipelined.Send(std::string(kEcho) + kEcho + "GET /healthz HTTP/1.1\r\nConnection: close\r\n\r\n"));
  const std::string answers = pipelined.ReadUntilClosed();
  size_t answered = 0;
  for (size_t at = answers.find("HTTP/1.1 200 "); at != std::string::npos; at = answers.find("HTTP/1.1 200 ", at + 1)) {
    ++answered;
  }
  EXPECT_EQ(answered, 3u) << answers;
  EXPECT_NE(answers.find(R"({"echo":{"a":1}})"), std::string::npos);

  // A Range header is ignored, not applied: the whole body, status 200.
  RawConnection ranged(served.port);
  ASSERT_TRUE(ranged.Send("GET /healthz HTTP/1.1\r\nRange: bytes=0-1\r\nConnection: close\r\n\r\n"));
  const std::string whole = ranged.ReadUntilClosed();
  EXPECT_EQ(StatusOf(whole), 200) << whole;
  EXPECT_TRUE(BodyOf(whole).is_object()) << whole;

  // The refusals were counted like every request.
  const std::string metrics = served.registry.RenderPrometheusText();
  EXPECT_NE(metrics.find(R"(drcd_http_requests_total{route="unmatched",method="POST",code="413"} 2)"),
            std::string::npos)
      << metrics;
}

TEST(HttpServerGuardTest, SlowClientsDoNotStallHealthOrOtherClients) {
  HttpServerOptions options;
  options.head_timeout = 2000ms;  // short, so that the test sees it pass
  ServedApplication served(options);
  ASSERT_GT(served.port, 0);
  const size_t threads_before = ProcessThreads();

  // 50 clients from one address that never finish their head: 32 are
  // served (the per-client default), 18 are over the limit.
  constexpr int kSlowClients = 50;
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < kSlowClients; ++i) {
    slow.push_back(std::make_unique<RawConnection>(served.port));
    ASSERT_TRUE(slow.back()->connected());
    ASSERT_TRUE(slow.back()->Send("GET /healthz HTTP/1.1\r\nX-Slow: "));
  }
  ASSERT_TRUE(slow.front()->Send("a"));

  // /healthz and /metrics from the same address answer within 1 s.
  httplib::Client probe("127.0.0.1", served.port);
  probe.set_connection_timeout(1s);
  probe.set_read_timeout(1s);
  for (const char* path : {"/healthz", "/metrics", "/readyz"}) {
    httplib::Result answer = probe.Get(path);
    ASSERT_TRUE(answer) << path << ": " << httplib::to_string(answer.error());
    EXPECT_EQ(answer->status, std::string(path) == "/readyz" ? 503 : 200) << path;
  }
  // Other requests from this address are refused with 503 + Retry-After.
  RawConnection refused(served.port);
  ASSERT_TRUE(refused.Send(kEcho));
  const std::string overloaded = refused.ReadUntilClosed();
  EXPECT_EQ(StatusOf(overloaded), 503) << overloaded;
  EXPECT_EQ(BodyOf(overloaded)["type"], "urn:drc:problem:overloaded");
  EXPECT_EQ(HeaderOf(overloaded, "Retry-After"), "1");
  // Another client address is served in full.
  RawConnection other(served.port, "127.0.0.2");
  ASSERT_TRUE(other.Send(kEcho));
  EXPECT_EQ(StatusOf(other.ReadUntilClosed()), 200);

  // One thread per connection at most, and none for the queue (the slack
  // covers the pool's own threads and a sanitizer runtime's background one).
  EXPECT_LE(ProcessThreads(), threads_before + kSlowClients + 10);

  // A slow client that keeps trickling is still cut at the head deadline:
  // the first one sends a byte every 200 ms.
  const auto trickle_start = std::chrono::steady_clock::now();
  bool cut = false;
  while (std::chrono::steady_clock::now() - trickle_start < 6s) {
    if (!slow.front()->Send("a")) {
      cut = true;
      break;
    }
    std::this_thread::sleep_for(200ms);
  }
  EXPECT_TRUE(cut) << "a trickling client kept its connection past the head deadline";
  bool closed = false;
  EXPECT_EQ(slow.back()->ReadUntilClosed(&closed), "");
  EXPECT_TRUE(closed);

  // Once they are gone, the address is served in full again.
  slow.clear();
  httplib::Client client("127.0.0.1", served.port);
  client.set_read_timeout(2s);
  httplib::Result echoed = client.Post("/v1/echo", R"({"a":1})", "application/json");
  ASSERT_TRUE(echoed);
  EXPECT_EQ(echoed->status, 200);
}

TEST(HttpServerGuardTest, TheTotalLimitHoldsAcrossClientAddresses) {
  HttpServerOptions options;
  options.max_connections = 3;
  options.max_connections_per_client = 2;
  options.max_over_limit_connections = 2;
  ServedApplication served(options);
  ASSERT_GT(served.port, 0);
  // Three idle connections (two addresses) take every served slot.
  RawConnection first(served.port, "127.0.0.1");
  RawConnection second(served.port, "127.0.0.1");
  RawConnection third(served.port, "127.0.0.2");
  ASSERT_TRUE(first.Send("G"));
  ASSERT_TRUE(second.Send("G"));
  ASSERT_TRUE(third.Send("G"));
  std::this_thread::sleep_for(200ms);  // let the server count them
  RawConnection fourth(served.port, "127.0.0.3");
  ASSERT_TRUE(fourth.Send(kEcho));
  const std::string refused = fourth.ReadUntilClosed();
  EXPECT_EQ(StatusOf(refused), 503) << refused;
  RawConnection health(served.port, "127.0.0.3");
  ASSERT_TRUE(health.Send("GET /healthz HTTP/1.1\r\n\r\n"));
  EXPECT_EQ(StatusOf(health.ReadUntilClosed()), 200);

  // Past the over-limit lane too: a head that is there at once is still
  // answered if operational, a connection that sends nothing gets 503.
  RawConnection over_a(served.port, "127.0.0.4");
  RawConnection over_b(served.port, "127.0.0.4");
  ASSERT_TRUE(over_a.Send("G"));
  ASSERT_TRUE(over_b.Send("G"));
  std::this_thread::sleep_for(200ms);
  RawConnection silent(served.port, "127.0.0.5");
  const std::string closed_at_once = silent.ReadUntilClosed();
  EXPECT_EQ(StatusOf(closed_at_once), 503) << closed_at_once;
  EXPECT_EQ(BodyOf(closed_at_once)["type"], "urn:drc:problem:overloaded");
  RawConnection flood_probe(served.port, "127.0.0.5");
  ASSERT_TRUE(flood_probe.Send("GET /metrics HTTP/1.1\r\n\r\n"));
  EXPECT_EQ(StatusOf(flood_probe.ReadUntilClosed()), 200);
  // The over-limit lane cuts a trickling head after its shorter timeout
  // (1 s): the connection is closed without an answer.
  bool closed = false;
  EXPECT_EQ(over_a.ReadUntilClosed(&closed), "");
  EXPECT_TRUE(closed);

  // Stop does not wait for the head deadline of the connections it holds.
  std::future<void> stopped = std::async(std::launch::async, [&served] { served.server.Stop(); });
  EXPECT_EQ(stopped.wait_for(2s), std::future_status::ready);
  EXPECT_EQ(first.ReadUntilClosed(&closed), "");
  EXPECT_TRUE(closed);
}

TEST(HttpServerGuardTest, DescriptorsAboveFdSetsizeAreServed) {
  ServedApplication served;
  ASSERT_GT(served.port, 0);
  // Push this process's descriptors past FD_SETSIZE (1024), so that the
  // server's accepted socket is above it: a daemon with hundreds of
  // connections gets there, and an httplib built to wait with select()
  // answers such sockets 500 (Debian's waits with poll()).
  std::vector<int> fillers;
  while (fillers.size() < 1100) {
    const int fd = ::open("/dev/null", O_RDONLY);
    if (fd < 0) break;
    fillers.push_back(fd);
  }
  if (fillers.empty() || fillers.back() < 1024) {
    for (int fd : fillers) ::close(fd);
    GTEST_SKIP() << "the descriptor limit is below 1100";
  }
  std::string answer;
  {
    RawConnection connection(served.port);
    ASSERT_TRUE(connection.Send(std::string(kEcho).replace(24, 0, "Connection: close\r\n")));
    answer = connection.ReadUntilClosed();
  }
  for (int fd : fillers) ::close(fd);
  EXPECT_EQ(StatusOf(answer), 200) << answer;
  EXPECT_EQ(BodyOf(answer), json::parse(R"({"echo":{"a":1}})"));
}

TEST(HttpServerGuardTest, APortInUseIsRefusedNotShared) {
  ServedApplication first;
  ASSERT_GT(first.port, 0);
  EchoApplication other(kLimit);
  HttpServer second(other.application);
  StatusOr<int> refused = second.Start("127.0.0.1", first.port);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(refused.status().message(), "cannot listen on 127.0.0.1:" + std::to_string(first.port) +
                                            ": the address is in use (another process listens on it)");
  EXPECT_EQ(second.port(), 0);
  // The first server still answers.
  httplib::Client client("127.0.0.1", first.port);
  httplib::Result health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

}  // namespace
}  // namespace drc::http
