#include "server/daemon/drcd_routes.h"

#include <gtest/gtest.h>

namespace drc::daemon {
namespace {

http::RequestContext Context(const http::Principal& principal, const std::string& text,
                             std::chrono::steady_clock::time_point at) {
  return http::RequestContext{principal, nullptr, text, text, at};
}

TEST(RequestDeadline, HeaderOrDefaultFromArrival) {
  http::Principal principal;
  const std::string route = "/v1/tighten";
  const auto arrival = std::chrono::steady_clock::now();
  http::HttpRequest request;
  auto deadline = RequestDeadline(request, Context(principal, route, arrival), std::chrono::milliseconds(10000));
  ASSERT_TRUE(deadline.ok());
  EXPECT_EQ(*deadline - arrival, std::chrono::milliseconds(10000));
  request.headers.emplace("drc-deadline-ms", "250");
  deadline = RequestDeadline(request, Context(principal, route, arrival), std::chrono::milliseconds(10000));
  ASSERT_TRUE(deadline.ok());
  EXPECT_EQ(*deadline - arrival, std::chrono::milliseconds(250));
}

TEST(RequestDeadline, BadHeaderNamesIt) {
  http::Principal principal;
  const std::string route = "/v1/tighten";
  for (const char* value : {"", "0", "-5", "12x", "3600001"}) {
    http::HttpRequest request;
    request.headers.emplace("drc-deadline-ms", value);
    auto deadline =
        RequestDeadline(request, Context(principal, route, std::chrono::steady_clock::now()), std::chrono::seconds(1));
    ASSERT_FALSE(deadline.ok()) << value;
    EXPECT_EQ(deadline.status().field(), "/headers/drc-deadline-ms");
  }
}

}  // namespace
}  // namespace drc::daemon
