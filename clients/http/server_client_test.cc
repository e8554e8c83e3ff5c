#include "clients/http/server_client.h"

#include <cstdlib>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>

namespace drc::http_client {
namespace {

TEST(StatusFromProblem, ReadsTypeDetailAndField) {
  const Status invalid = StatusFromProblem(
      422, R"({"type":"urn:drc:problem:invalid-argument","title":"Invalid request","status":422,)"
           R"("detail":"must be at least 1","field":"/n"})");
  EXPECT_EQ(invalid.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(invalid.message(), "must be at least 1");
  EXPECT_EQ(invalid.field(), "/n");
  EXPECT_EQ(StatusFromProblem(503, R"({"type":"urn:drc:problem:overloaded","detail":"queue full"})").code(),
            StatusCode::kUnavailable);
  EXPECT_EQ(StatusFromProblem(504, R"({"type":"urn:drc:problem:deadline-exceeded","detail":"late"})").code(),
            StatusCode::kDeadlineExceeded);
  EXPECT_EQ(StatusFromProblem(500, R"({"type":"urn:drc:problem:internal","detail":"bug"})").code(),
            StatusCode::kInternal);
  const Status not_problem = StatusFromProblem(502, "<html>bad gateway</html>");
  EXPECT_EQ(not_problem.code(), StatusCode::kInternal);
  EXPECT_NE(not_problem.message().find("502"), std::string::npos);
}

TEST(StatusFromProblem, A401SaysToSetDrcToken) {
  for (const char* body : {R"({"type":"urn:drc:problem:unauthorized","title":"Unauthorized","status":401,)"
                           R"("detail":"a valid bearer token is required"})",
                           "not a problem"}) {
    const Status status = StatusFromProblem(401, body);
    EXPECT_EQ(status.code(), StatusCode::kUnauthenticated) << body;
    EXPECT_EQ(status.ToString(), "unauthenticated: set DRC_TOKEN to a token of the daemon's --tokens file");
  }
}

// A stand-in for drcd on 127.0.0.1, any free port, for as long as it lives;
// `routes` installs its handlers before it listens.
class FakeDrcd {
 public:
  explicit FakeDrcd(const std::function<void(httplib::Server&)>& routes) {
    routes(server_);
    port_ = server_.bind_to_any_port("127.0.0.1");
    serving_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~FakeDrcd() {
    server_.stop();
    serving_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }

 private:
  httplib::Server server_;
  int port_ = -1;
  std::thread serving_;
};

constexpr const char* kUnauthorizedBody =
    R"({"type":"urn:drc:problem:unauthorized","title":"Unauthorized","status":401,)"
    R"("detail":"a valid bearer token is required"})";

// A daemon with tokens asked without DRC_TOKEN: what `drc --server` prints.
TEST(PostToServer, WithoutDrcTokenA401SaysToSetIt) {
  FakeDrcd drcd([](httplib::Server& server) {
    server.Post("/v1/radius", [](const httplib::Request& request, httplib::Response& response) {
      response.status = request.has_header("Authorization") ? 200 : 401;
      response.set_content(kUnauthorizedBody, "application/problem+json");
    });
  });
  ASSERT_GT(drcd.port(), 0);
  unsetenv("DRC_TOKEN");
  const Status status = PostToServer(drcd.url(), "radius", {{"n", 34}, {"alpha", 0.05}}, 5).status();
  EXPECT_EQ(status.ToString(), "unauthenticated: set DRC_TOKEN to a token of the daemon's --tokens file");
}

TEST(DeleteOnServer, DeletesAndReadsTheProblemOfAFailure) {
  std::vector<std::string> deleted;
  FakeDrcd drcd([&deleted](httplib::Server& server) {
    server.Delete("/v1/controllers/c-1", [&deleted](const httplib::Request& request, httplib::Response& response) {
      deleted.push_back(request.path);
      response.status = 204;
    });
    server.Delete("/v1/controllers/c-2", [](const httplib::Request&, httplib::Response& response) {
      response.status = 404;
      response.set_content(R"({"type":"urn:drc:problem:not-found","detail":"no controller c-2"})",
                           "application/problem+json");
    });
  });
  ASSERT_GT(drcd.port(), 0);
  EXPECT_TRUE(DeleteOnServer(drcd.url(), "controllers/c-1", 5).ok());
  EXPECT_EQ(deleted, std::vector<std::string>{"/v1/controllers/c-1"});
  const Status missing = DeleteOnServer(drcd.url(), "controllers/c-2", 5);
  EXPECT_EQ(missing.code(), StatusCode::kNotFound);
  EXPECT_EQ(missing.message(), "no controller c-2");
  EXPECT_EQ(DeleteOnServer("localhost:1", "controllers/c-1").field(), "--server");
}

TEST(PostToServer, RejectsAUrlThatIsNotHttpHostPort) {
  for (const char* url : {"localhost:8080", "https://127.0.0.1", "http://127.0.0.1:8080/v1", "http://"}) {
    EXPECT_EQ(PostToServer(url, "radius", nlohmann::json::object()).status().field(), "--server") << url;
  }
}

TEST(PostToServer, AnUnreachableDaemonIsUnavailable) {
  // Port 9 (discard) on loopback: nothing listens there on this machine.
  EXPECT_EQ(PostToServer("http://127.0.0.1:9", "radius", {{"n", 34}, {"alpha", 0.05}}, 5).status().code(),
            StatusCode::kUnavailable);
}

}  // namespace
}  // namespace drc::http_client
