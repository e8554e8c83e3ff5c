// End-to-end tests of HttpApplication without sockets: a fake application
// route plus the built-in operational routes, through every refusal path.
#include "server/http/http_application.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/http/problem.h"

namespace drc::http {
namespace {

using json = nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kToken = "s3cret-token-value";

std::string Header(const HttpResponse& response, const char* name) {
  std::optional<std::string_view> value = FindHeader(response, name);
  return value ? std::string(*value) : "<absent>";
}

json ProblemBody(const HttpResponse& response) {
  EXPECT_EQ(response.content_type, "application/problem+json") << response.body;
  json body = json::parse(response.body);
  EXPECT_EQ(body["status"], response.status);
  return body;
}

class HttpApplicationTest : public ::testing::Test {
 protected:
  HttpApplicationTest() : application_(MakeOptions(), Authenticator(), registry_) {
    Router& routes = application_.router();
    // The fake "application": echoes what the adapter established.
    EXPECT_TRUE(routes
                    .Add(
                        "POST", "/v1/things/{id}/poke",
                        [](const HttpRequest& request, const RequestContext& context) {
                          return JsonResponse(200, {{"id", request.path_params.at("id")},
                                                    {"owner", context.principal.owner_key},
                                                    {"body", *context.json_body},
                                                    {"route", context.route},
                                                    {"request_id", context.request_id}});
                        },
                        {.requires_auth = true, .json_body = true})
                    .ok());
    EXPECT_TRUE(routes
                    .Add(
                        "GET", "/v1/things/{id}",
                        [](const HttpRequest& request, const RequestContext&) {
                          if (request.path_params.at("id") == "missing") {
                            return ProblemFromStatus(Status(StatusCode::kNotFound, "no thing missing"));
                          }
                          return JsonResponse(200, {{"id", request.path_params.at("id")}});
                        })
                    .ok());
    EXPECT_TRUE(routes
                    .Add("DELETE", "/v1/things/{id}",
                         [](const HttpRequest&, const RequestContext&) -> HttpResponse {
                           throw std::runtime_error("secret internal detail /etc/passwd");
                         })
                    .ok());
  }

  HttpApplicationOptions MakeOptions() {
    HttpApplicationOptions options;
    options.max_body_bytes = 1024;
    options.version = "9.9.9";
    options.openapi_yaml = "openapi: 3.1.0\ninfo: {}\n";
    options.log_sink = [this](std::string_view line) { log_lines_.emplace_back(line); };
    options.readiness = [this]() -> StatusOr<json> {
      if (!ready_) return Status(StatusCode::kUnavailable, "no worker is alive");
      return json{{"status", "ready"}, {"workers", 2}, {"workers_alive", 2},
                  {"queue_depth", 0},  {"queue_capacity", 64}};
    };
    return options;
  }
  static BearerAuthenticator Authenticator() {
    StatusOr<BearerAuthenticator> authenticator =
        BearerAuthenticator::FromTokenLines(std::string(kToken) + "\nother-token\n", "test");
    EXPECT_TRUE(authenticator.ok());
    return *authenticator;
  }

  static HttpRequest Request(std::string method, std::string path, std::string body = "",
                             bool authorized = true) {
    HttpRequest request;
    request.method = std::move(method);
    request.path = std::move(path);
    request.body = std::move(body);
    request.remote_address = "127.0.0.1:40000";
    if (authorized) request.headers.emplace("authorization", std::string("Bearer ") + kToken);
    if (!request.body.empty()) request.headers.emplace("content-type", "application/json");
    return request;
  }

  json LastLog() {
    EXPECT_FALSE(log_lines_.empty());
    return log_lines_.empty() ? json() : json::parse(log_lines_.back());
  }

  MetricsRegistry registry_;
  std::vector<std::string> log_lines_;
  bool ready_ = true;
  HttpApplication application_;
};

TEST_F(HttpApplicationTest, DispatchesWithParamsPrincipalAndParsedBody) {
  HttpResponse response = application_.Handle(Request("POST", "/v1/things/t-1/poke", R"({"a":[1,2]})"));
  ASSERT_EQ(response.status, 200) << response.body;
  EXPECT_EQ(response.content_type, "application/json");
  json body = json::parse(response.body);
  EXPECT_EQ(body["id"], "t-1");
  EXPECT_EQ(body["owner"], Sha256Hex(kToken));
  EXPECT_EQ(body["body"], json::parse(R"({"a":[1,2]})"));
  EXPECT_EQ(body["route"], "/v1/things/{id}/poke");
  EXPECT_EQ(body["request_id"], Header(response, "X-Request-Id"));

  json log = LastLog();
  EXPECT_EQ(log["route"], "/v1/things/{id}/poke");
  EXPECT_EQ(log["method"], "POST");
  EXPECT_EQ(log["status"], 200);
  EXPECT_EQ(log["owner"], Sha256Hex(kToken).substr(0, 12));
  EXPECT_EQ(log["request_id"], Header(response, "X-Request-Id"));
}

TEST_F(HttpApplicationTest, RequestIdIsEchoedWhenSaneAndGeneratedOtherwise) {
  HttpRequest request = Request("GET", "/v1/things/a");
  request.headers.emplace("x-request-id", "client-id_1.2~3");
  EXPECT_EQ(Header(application_.Handle(request), "X-Request-Id"), "client-id_1.2~3");

  for (const char* insane : {"has space", "quote\"", "", "ünïcode",
                             "0123456789012345678901234567890123456789012345678901234567890123456789"}) {
    HttpRequest bad = Request("GET", "/v1/things/a");
    bad.headers.emplace("x-request-id", insane);
    std::string id = Header(application_.Handle(bad), "X-Request-Id");
    EXPECT_NE(id, insane);
    EXPECT_TRUE(SaneRequestId(id).has_value()) << id;
    EXPECT_EQ(id.rfind("r-", 0), 0u);
  }
  EXPECT_NE(NewRequestId(), NewRequestId());
}

TEST_F(HttpApplicationTest, MissingWrongAndOtherSchemeTokensGet401) {
  HttpResponse missing = application_.Handle(Request("GET", "/v1/things/a", "", false));
  EXPECT_EQ(missing.status, 401);
  EXPECT_EQ(ProblemBody(missing)["type"], "urn:drc:problem:unauthorized");
  EXPECT_EQ(Header(missing, "WWW-Authenticate"), R"(Bearer realm="drcd")");

  HttpRequest wrong = Request("GET", "/v1/things/a", "", false);
  wrong.headers.emplace("authorization", "Bearer not-a-token");
  HttpResponse wrong_response = application_.Handle(wrong);
  EXPECT_EQ(wrong_response.status, 401);
  EXPECT_THAT(Header(wrong_response, "WWW-Authenticate"), HasSubstr("invalid_token"));
  EXPECT_FALSE(LastLog().contains("owner"));

  HttpRequest basic = Request("GET", "/v1/things/a", "", false);
  basic.headers.emplace("authorization", std::string("Basic ") + kToken);
  EXPECT_EQ(application_.Handle(basic).status, 401);
}

TEST_F(HttpApplicationTest, OversizedBodyGets413BeforeAuth) {
  HttpRequest request = Request("POST", "/v1/things/a/poke", std::string(1025, ' '), false);
  HttpResponse response = application_.Handle(request);
  EXPECT_EQ(response.status, 413);
  json body = ProblemBody(response);
  EXPECT_EQ(body["type"], "urn:drc:problem:payload-too-large");
  EXPECT_EQ(body["detail"], "JSON text of 1025 bytes exceeds the limit of 1024 bytes");
  // Exactly at the limit is fine (here: valid JSON padded with spaces).
  std::string at_limit = "{}" + std::string(1022, ' ');
  EXPECT_EQ(application_.Handle(Request("POST", "/v1/things/a/poke", at_limit)).status, 200);
}

TEST_F(HttpApplicationTest, MalformedJsonGets400WithPointer) {
  struct Case {
    const char* body;
    const char* field;
    const char* detail_part;
  };
  const Case cases[] = {
      {R"({"a": })", "", "malformed JSON at byte"},
      {R"({"a": 1} trailing)", "", "malformed JSON at byte"},
      {R"({"method": {"epsilon": 1, "epsilon": 2}})", "/method/epsilon", "duplicate field"},
      {R"({"x": [1, 1e999]})", "/x/1", "finite"},
      {"// comment\n{}", "", "malformed JSON"},
  };
  for (const Case& c : cases) {
    HttpResponse response = application_.Handle(Request("POST", "/v1/things/a/poke", c.body));
    EXPECT_EQ(response.status, 400) << c.body;
    json body = ProblemBody(response);
    EXPECT_EQ(body["type"], "urn:drc:problem:malformed-json");
    EXPECT_EQ(body["field"], c.field) << c.body;
    EXPECT_THAT(body["detail"].get<std::string>(), HasSubstr(c.detail_part)) << c.body;
  }
  std::string deep(129, '[');
  deep += std::string(129, ']');
  HttpResponse too_deep = application_.Handle(Request("POST", "/v1/things/a/poke", deep));
  EXPECT_EQ(too_deep.status, 400);
  EXPECT_THAT(ProblemBody(too_deep)["detail"].get<std::string>(), HasSubstr("deeper than 128"));
  std::string ok_depth(128, '[');
  ok_depth += std::string(128, ']');
  EXPECT_EQ(application_.Handle(Request("POST", "/v1/things/a/poke", ok_depth)).status, 200);
  // An empty body is not a JSON document.
  HttpRequest empty = Request("POST", "/v1/things/a/poke");
  empty.headers.emplace("content-type", "application/json");
  EXPECT_EQ(application_.Handle(empty).status, 400);
}

TEST_F(HttpApplicationTest, NonJsonContentTypeGets415) {
  for (const char* type : {"text/plain", "application/jsonx", "application/x-www-form-urlencoded"}) {
    HttpRequest request = Request("POST", "/v1/things/a/poke");
    request.body = "{}";
    request.headers.emplace("content-type", type);
    HttpResponse response = application_.Handle(request);
    EXPECT_EQ(response.status, 415) << type;
    EXPECT_EQ(ProblemBody(response)["type"], "urn:drc:problem:unsupported-media-type");
  }
  HttpRequest none = Request("POST", "/v1/things/a/poke");
  none.body = "{}";
  EXPECT_EQ(application_.Handle(none).status, 415);

  HttpRequest with_charset = Request("POST", "/v1/things/a/poke");
  with_charset.body = "{}";
  with_charset.headers.emplace("content-type", "Application/JSON; charset=utf-8");
  EXPECT_EQ(application_.Handle(with_charset).status, 200);
}

TEST_F(HttpApplicationTest, UnknownRouteGets404AndOtherMethodGets405) {
  HttpResponse unknown = application_.Handle(Request("GET", "/v2/nothing"));
  EXPECT_EQ(unknown.status, 404);
  EXPECT_EQ(ProblemBody(unknown)["type"], "urn:drc:problem:not-found");
  EXPECT_EQ(LastLog()["route"], "unmatched");

  HttpResponse wrong_method = application_.Handle(Request("PUT", "/v1/things/a"));
  EXPECT_EQ(wrong_method.status, 405);
  EXPECT_EQ(ProblemBody(wrong_method)["type"], "urn:drc:problem:method-not-allowed");
  EXPECT_EQ(Header(wrong_method, "Allow"), "DELETE, GET");

  HttpResponse handler_not_found = application_.Handle(Request("GET", "/v1/things/missing"));
  EXPECT_EQ(handler_not_found.status, 404);
  EXPECT_EQ(ProblemBody(handler_not_found)["detail"], "no thing missing");
}

TEST_F(HttpApplicationTest, TraceAndConnectAre405OnEveryPath) {
  for (const char* method : {"TRACE", "CONNECT"}) {
    HttpResponse known = application_.Handle(Request(method, "/v1/things/a"));
    EXPECT_EQ(known.status, 405) << method;
    EXPECT_EQ(ProblemBody(known)["type"], "urn:drc:problem:method-not-allowed");
    EXPECT_EQ(Header(known, "Allow"), "DELETE, GET");
    // An unknown path allows no method (RFC 9110: an empty Allow).
    HttpResponse unknown = application_.Handle(Request(method, "example.org:443"));
    EXPECT_EQ(unknown.status, 405) << method;
    EXPECT_EQ(Header(unknown, "Allow"), "");
  }
  // Other unknown methods keep the router's answers.
  EXPECT_EQ(application_.Handle(Request("BREW", "/v1/things/a")).status, 405);
  EXPECT_EQ(application_.Handle(Request("BREW", "/v2/nothing")).status, 404);
}

TEST(HttpApplicationOperationalPathTest, OnlyTheThreeOperationalRoutes) {
  EXPECT_TRUE(IsOperationalPath("/healthz"));
  EXPECT_TRUE(IsOperationalPath("/readyz"));
  EXPECT_TRUE(IsOperationalPath("/metrics"));
  EXPECT_FALSE(IsOperationalPath("/healthz/"));
  EXPECT_FALSE(IsOperationalPath("/v1/openapi.yaml"));
}

TEST_F(HttpApplicationTest, ThrowingHandlerGets500WithoutLeakingTheMessage) {
  HttpResponse response = application_.Handle(Request("DELETE", "/v1/things/a"));
  EXPECT_EQ(response.status, 500);
  json body = ProblemBody(response);
  EXPECT_EQ(body["type"], "urn:drc:problem:internal");
  EXPECT_THAT(response.body, Not(HasSubstr("passwd")));
  EXPECT_THAT(body["detail"].get<std::string>(), HasSubstr(Header(response, "X-Request-Id")));
  json log = LastLog();
  EXPECT_EQ(log["status"], 500);
  EXPECT_THAT(log["error"].get<std::string>(), HasSubstr("secret internal detail"));
}

TEST_F(HttpApplicationTest, ProblemsCarryTheRequestIdAsInstance) {
  HttpRequest request = Request("GET", "/v2/nothing");
  request.headers.emplace("x-request-id", "trace-42");
  EXPECT_EQ(ProblemBody(application_.Handle(request))["instance"], "trace-42");
}

TEST_F(HttpApplicationTest, OperationalRoutes) {
  HttpResponse health = application_.Handle(Request("GET", "/healthz", "", false));
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(json::parse(health.body), (json{{"status", "ok"}, {"version", "9.9.9"}}));
  EXPECT_FALSE(LastLog().contains("owner"));

  HttpResponse ready = application_.Handle(Request("GET", "/readyz", "", false));
  EXPECT_EQ(ready.status, 200);
  EXPECT_EQ(json::parse(ready.body)["status"], "ready");
  ready_ = false;
  HttpResponse not_ready = application_.Handle(Request("GET", "/readyz", "", false));
  EXPECT_EQ(not_ready.status, 503);
  EXPECT_EQ(ProblemBody(not_ready)["type"], "urn:drc:problem:unavailable");
  EXPECT_EQ(ProblemBody(not_ready)["detail"], "no worker is alive");
  EXPECT_EQ(Header(not_ready, "Retry-After"), "1");

  // The contract gives /v1/openapi.yaml no `security: []`: it needs a token.
  EXPECT_EQ(application_.Handle(Request("GET", "/v1/openapi.yaml", "", false)).status, 401);
  HttpResponse openapi = application_.Handle(Request("GET", "/v1/openapi.yaml"));
  EXPECT_EQ(openapi.status, 200);
  EXPECT_EQ(openapi.content_type, "application/yaml");
  EXPECT_EQ(openapi.body, "openapi: 3.1.0\ninfo: {}\n");

  HttpResponse metrics = application_.Handle(Request("GET", "/metrics", "", false));
  EXPECT_EQ(metrics.status, 200);
  EXPECT_EQ(metrics.content_type, "text/plain; version=0.0.4");
  // Counts the requests handled before this one, by route template.
  EXPECT_THAT(metrics.body, HasSubstr(R"(drcd_http_requests_total{route="/healthz",method="GET",code="200"} 1)"));
  EXPECT_THAT(metrics.body, HasSubstr(R"(drcd_http_requests_total{route="/readyz",method="GET",code="503"} 1)"));
  EXPECT_THAT(metrics.body,
              HasSubstr(R"(drcd_http_request_duration_seconds_count{route="/v1/openapi.yaml"} 2)"));
  EXPECT_THAT(metrics.body, HasSubstr("# TYPE drcd_queue_depth gauge"));
}

TEST_F(HttpApplicationTest, TokenAndBodyNeverReachTheLog) {
  (void)application_.Handle(Request("POST", "/v1/things/a/poke", R"({"payload":"body-secret"})"));
  HttpRequest wrong = Request("GET", "/v1/things/a", "", false);
  wrong.headers.emplace("authorization", "Bearer wrong-secret-token");
  (void)application_.Handle(wrong);
  (void)application_.Handle(Request("DELETE", "/v1/things/a"));
  ASSERT_EQ(log_lines_.size(), 3u);
  for (const std::string& line : log_lines_) {
    EXPECT_THAT(line, Not(HasSubstr(kToken)));
    EXPECT_THAT(line, Not(HasSubstr("wrong-secret-token")));
    EXPECT_THAT(line, Not(HasSubstr("body-secret")));
    EXPECT_THAT(line, Not(HasSubstr("Bearer")));
  }
}

TEST(HttpApplicationWithoutTokensTest, EveryRequestIsAnonymous) {
  MetricsRegistry registry;
  HttpApplicationOptions options;
  options.log_sink = [](std::string_view) {};
  HttpApplication application(options, BearerAuthenticator(), registry);
  ASSERT_TRUE(application.router()
                  .Add("GET", "/v1/whoami",
                       [](const HttpRequest&, const RequestContext& context) {
                         return JsonResponse(200, {{"owner", context.principal.owner_key}});
                       })
                  .ok());
  HttpRequest request;
  request.method = "GET";
  request.path = "/v1/whoami";
  HttpResponse response = application.Handle(request);
  ASSERT_EQ(response.status, 200);
  EXPECT_EQ(json::parse(response.body)["owner"], "anonymous");
  // Not configured: /readyz is not ready rather than falsely ready.
  request.path = "/readyz";
  EXPECT_EQ(application.Handle(request).status, 503);
}

// POST {} to a JSON route of an application whose body parser is `parser`.
HttpResponse PostThroughParser(JsonBodyParser parser) {
  MetricsRegistry registry;
  HttpApplicationOptions options;
  options.log_sink = [](std::string_view) {};
  options.parse_json = std::move(parser);
  HttpApplication application(options, BearerAuthenticator(), registry);
  EXPECT_TRUE(application.router()
                  .Add("POST", "/v1/x",
                       [](const HttpRequest&, const RequestContext&) { return NoContentResponse(); },
                       {.requires_auth = true, .json_body = true})
                  .ok());
  HttpRequest request;
  request.method = "POST";
  request.path = "/v1/x";
  request.body = "{}";
  request.headers.emplace("content-type", "application/json");
  return application.Handle(request);
}

TEST(HttpApplicationParserTest, ParserContentLimitsAre422WithTheirField) {
  HttpResponse response = PostThroughParser([](std::string_view) -> StatusOr<json> {
    return Status(StatusCode::kResourceExhausted, "has more than 2 entries", "/rows");
  });
  EXPECT_EQ(response.status, 422);
  json body = json::parse(response.body);
  EXPECT_EQ(body["type"], "urn:drc:problem:resource-limit");
  EXPECT_EQ(body["field"], "/rows");
}

TEST(HttpApplicationParserTest, InjectedParserFailuresAre400WithTheirField) {
  HttpResponse response = PostThroughParser([](std::string_view) -> StatusOr<json> {
    return Status::Invalid("/a~1b", "custom rejection");
  });
  EXPECT_EQ(response.status, 400);
  json body = json::parse(response.body);
  EXPECT_EQ(body["field"], "/a~1b");
  EXPECT_EQ(body["detail"], "custom rejection");
}

}  // namespace
}  // namespace drc::http
