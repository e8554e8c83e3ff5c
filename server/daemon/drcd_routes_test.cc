#include "server/daemon/drcd_routes.h"

#include <string>

#include <gtest/gtest.h>

#include "api/json_codec.h"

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
  const DeadlinePolicy policy{std::chrono::milliseconds(10000), std::chrono::milliseconds(60000)};
  auto deadline = RequestDeadline(request, Context(principal, route, arrival), policy);
  ASSERT_TRUE(deadline.ok());
  EXPECT_EQ(*deadline - arrival, std::chrono::milliseconds(10000));
  request.headers.emplace("drc-deadline-ms", "250");
  deadline = RequestDeadline(request, Context(principal, route, arrival), policy);
  ASSERT_TRUE(deadline.ok());
  EXPECT_EQ(*deadline - arrival, std::chrono::milliseconds(250));
}

TEST(RequestDeadline, BadHeaderNamesIt) {
  http::Principal principal;
  const std::string route = "/v1/tighten";
  const DeadlinePolicy policy{std::chrono::seconds(1), std::chrono::milliseconds(60000)};
  for (const char* value : {"", "0", "-5", "12x", "60001", "3600000"}) {
    http::HttpRequest request;
    request.headers.emplace("drc-deadline-ms", value);
    auto deadline = RequestDeadline(request, Context(principal, route, std::chrono::steady_clock::now()), policy);
    ASSERT_FALSE(deadline.ok()) << value;
    EXPECT_EQ(deadline.status().field(), "/headers/drc-deadline-ms");
    EXPECT_EQ(deadline.status().message(), "Drc-Deadline-Ms must be an integer from 1 to 60000");
  }
  http::HttpRequest at_cap;
  at_cap.headers.emplace("drc-deadline-ms", "60000");
  const auto arrival = std::chrono::steady_clock::now();
  auto deadline = RequestDeadline(at_cap, Context(principal, route, arrival), policy);
  ASSERT_TRUE(deadline.ok());
  EXPECT_EQ(*deadline - arrival, std::chrono::milliseconds(60000));
}

const char* const kJsonRoutes[] = {"/v1/tighten",     "/v1/solve",
                                   "/v1/scenario-count", "/v1/mmd",
                                   "/v1/radius",      "/v1/controllers",
                                   "/v1/controllers/{id}/step", "/v1/controllers/{id}/reset",
                                   "/v1/experiments"};

TEST(ValidateRequestBody, ValidJsonThatIsNotAnObjectIsTheClientsMistake) {
  for (const char* route : kJsonRoutes) {
    for (const char* text : {"null", "42", "\"s\"", "[]", "true"}) {
      const Status status = ValidateRequestBody(route, nlohmann::json::parse(text));
      EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << route << " " << text;
      EXPECT_EQ(status.message(), "must be an object") << route << " " << text;
      EXPECT_EQ(status.field(), "") << route << " " << text;
    }
  }
}

TEST(ValidateRequestBody, NamesTheFieldAndAcceptsValidBodies) {
  EXPECT_TRUE(ValidateRequestBody("/v1/scenario-count", {{"level", 0.85}, {"beta", 0.15}, {"dimension", 2}}).ok());
  EXPECT_TRUE(ValidateRequestBody("/v1/controllers/{id}/step", {{"x", {10, 0}}}).ok());
  const Status unknown = ValidateRequestBody("/v1/controllers/{id}/step", {{"x", {10, 0}}, {"y", 1}});
  EXPECT_EQ(unknown.field(), "/y");
  EXPECT_EQ(ValidateRequestBody("/v1/mmd", {{"x", "no"}}).field(), "/x");
  EXPECT_EQ(ValidateRequestBody("/v1/nothing", nlohmann::json::object()).code(), StatusCode::kInternal);
}

TEST(ValidateRequestBody, DeepestBodyTheParserAcceptsIsRefusedAtItsField) {
  // {"x": [[[...0...]]]}: 127 brackets, 128 levels with the object, the
  // deepest document ParseJson accepts; the worker's job would add a level.
  const std::string text = R"({"x":)" + std::string(127, '[') + "0" + std::string(127, ']') + "}";
  StatusOr<nlohmann::json> body = drc::ParseJson(text, api::kRequestJsonLimits);
  ASSERT_TRUE(body.ok()) << body.status().ToString();
  const Status status = ValidateRequestBody("/v1/controllers/{id}/step", *body);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "/x/0");
}

}  // namespace
}  // namespace drc::daemon
