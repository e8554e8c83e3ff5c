#include "clients/http/server_client.h"

#include <gtest/gtest.h>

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
