// Tests of Router: template matching, path parameters, 404 and 405 outcomes.
#include "server/http/router.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::http {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

RouteHandler Answer(int status) {
  return [status](const HttpRequest&, const RequestContext&) {
    HttpResponse response;
    response.status = status;
    return response;
  };
}

class RouterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(router_.Add("POST", "/v1/controllers", Answer(201)).ok());
    ASSERT_TRUE(router_.Add("GET", "/v1/controllers", Answer(200)).ok());
    ASSERT_TRUE(router_.Add("GET", "/v1/controllers/{id}", Answer(200)).ok());
    ASSERT_TRUE(router_.Add("DELETE", "/v1/controllers/{id}", Answer(204)).ok());
    ASSERT_TRUE(router_.Add("POST", "/v1/controllers/{id}/step", Answer(200)).ok());
    ASSERT_TRUE(router_.Add("GET", "/v1/controllers/summary", Answer(299)).ok());
    ASSERT_TRUE(router_.Add("GET", "/healthz", Answer(200), {.requires_auth = false}).ok());
  }
  Router router_;
};

TEST_F(RouterTest, MatchesLiteralPath) {
  RouteMatch match = router_.Match("GET", "/healthz");
  ASSERT_NE(match.route, nullptr);
  EXPECT_EQ(match.route->path_template, "/healthz");
  EXPECT_FALSE(match.route->options.requires_auth);
  EXPECT_THAT(match.path_params, IsEmpty());
}

TEST_F(RouterTest, ExtractsPathParameters) {
  RouteMatch match = router_.Match("POST", "/v1/controllers/c-7f3a9e/step");
  ASSERT_NE(match.route, nullptr);
  EXPECT_EQ(match.route->path_template, "/v1/controllers/{id}/step");
  EXPECT_EQ(match.path_params.at("id"), "c-7f3a9e");
}

TEST_F(RouterTest, SameTemplateDifferentMethods) {
  RouteMatch get = router_.Match("GET", "/v1/controllers/c-1");
  RouteMatch remove = router_.Match("DELETE", "/v1/controllers/c-1");
  ASSERT_NE(get.route, nullptr);
  ASSERT_NE(remove.route, nullptr);
  EXPECT_EQ(get.route->method, "GET");
  EXPECT_EQ(remove.route->method, "DELETE");
}

TEST_F(RouterTest, LiteralSegmentBeatsParameter) {
  RouteMatch match = router_.Match("GET", "/v1/controllers/summary");
  ASSERT_NE(match.route, nullptr);
  EXPECT_EQ(match.route->path_template, "/v1/controllers/summary");
}

TEST_F(RouterTest, UnknownPathHasNoRouteAndNoMethods) {
  for (const char* path : {"/v2/controllers", "/v1/controllers/c-1/stepx", "/", "",
                           "/v1/controllers/", "/v1/controllers//step", "/healthz/"}) {
    RouteMatch match = router_.Match("GET", path);
    EXPECT_EQ(match.route, nullptr) << path;
    EXPECT_THAT(match.allowed_methods, IsEmpty()) << path;
  }
}

TEST_F(RouterTest, KnownPathOtherMethodListsAllowedMethodsSorted) {
  RouteMatch match = router_.Match("PUT", "/v1/controllers/c-1");
  EXPECT_EQ(match.route, nullptr);
  EXPECT_THAT(match.allowed_methods, ElementsAre("DELETE", "GET"));

  RouteMatch step = router_.Match("GET", "/v1/controllers/c-1/step");
  EXPECT_EQ(step.route, nullptr);
  EXPECT_THAT(step.allowed_methods, ElementsAre("POST"));
}

TEST_F(RouterTest, AllowedMethodsUnionOverMatchingTemplates) {
  // "/v1/controllers/summary" matches the literal GET and the {id} GET/DELETE.
  RouteMatch match = router_.Match("POST", "/v1/controllers/summary");
  EXPECT_EQ(match.route, nullptr);
  EXPECT_THAT(match.allowed_methods, ElementsAre("DELETE", "GET"));
}

TEST_F(RouterTest, HeadIsServedByGet) {
  RouteMatch match = router_.Match("HEAD", "/healthz");
  ASSERT_NE(match.route, nullptr);
  EXPECT_EQ(match.route->method, "GET");
}

TEST(RouterAddTest, RejectsMalformedTemplatesAndDuplicates) {
  Router router;
  EXPECT_FALSE(router.Add("GET", "no-slash", Answer(200)).ok());
  EXPECT_FALSE(router.Add("GET", "/a/{}", Answer(200)).ok());
  EXPECT_FALSE(router.Add("GET", "/a/{x", Answer(200)).ok());
  EXPECT_FALSE(router.Add("GET", "/a/x}y", Answer(200)).ok());
  EXPECT_FALSE(router.Add("GET", "/a//b", Answer(200)).ok());
  EXPECT_FALSE(router.Add("GET", "/a/{id}/{id}", Answer(200)).ok());
  EXPECT_FALSE(router.Add("GET", "/a", nullptr).ok());
  EXPECT_TRUE(router.Add("GET", "/a/{id}", Answer(200)).ok());
  Status duplicate = router.Add("GET", "/a/{id}", Answer(200));
  EXPECT_EQ(duplicate.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(duplicate.message(), ::testing::HasSubstr("already registered"));
  EXPECT_TRUE(router.Add("POST", "/a/{id}", Answer(200)).ok());
  EXPECT_EQ(router.routes().size(), 2u);
}

}  // namespace
}  // namespace drc::http
