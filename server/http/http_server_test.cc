// The one socket test of HttpServer: 127.0.0.1, an ephemeral port and an
// httplib::Client. Everything else about requests is tested without sockets
// in http_application_test.cc.
#include "server/http/http_server.h"

#include <httplib.h>

#include <chrono>
#include <algorithm>
#include <future>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/http/problem.h"

namespace drc::http {
namespace {

using json = nlohmann::json;
using ::testing::HasSubstr;

constexpr size_t kLimit = 64 * 1024;

TEST(HttpServerTest, RoundTripOversizedBodyAndPromptStop) {
  MetricsRegistry registry;
  HttpApplicationOptions options;
  options.max_body_bytes = kLimit;
  options.log_sink = [](std::string_view) {};
  HttpApplication application(options, BearerAuthenticator(), registry);
  ASSERT_TRUE(application.router()
                  .Add(
                      "POST", "/v1/echo",
                      [](const HttpRequest&, const RequestContext& context) {
                        return JsonResponse(200, {{"echo", *context.json_body}});
                      },
                      {.requires_auth = true, .json_body = true})
                  .ok());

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

}  // namespace
}  // namespace drc::http
