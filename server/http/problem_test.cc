// Tests of problem+json responses against api/openapi.yaml's Problem schema:
// required members, the type enum, fixed titles, status range, the field
// pointer pattern, and no members the schema does not declare
// (additionalProperties: false).
#include "server/http/problem.h"

#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::http {
namespace {

using json = nlohmann::json;
using ::testing::HasSubstr;

// The contract's Problem.type enum, copied from api/openapi.yaml.
const std::set<std::string> kContractTypes = {
    "urn:drc:problem:malformed-json",     "urn:drc:problem:unauthorized",
    "urn:drc:problem:not-found",          "urn:drc:problem:method-not-allowed",
    "urn:drc:problem:payload-too-large",  "urn:drc:problem:unsupported-media-type",
    "urn:drc:problem:invalid-argument",   "urn:drc:problem:resource-limit",
    "urn:drc:problem:overloaded",         "urn:drc:problem:deadline-exceeded",
    "urn:drc:problem:unavailable",        "urn:drc:problem:internal",
    "urn:drc:problem:malformed-request",  "urn:drc:problem:uri-too-long",
    "urn:drc:problem:header-fields-too-large",
    "urn:drc:problem:quota-exceeded",     "urn:drc:problem:insufficient-storage"};

// Checks `response` by hand against the Problem schema and returns its body.
json CheckProblemSchema(const HttpResponse& response) {
  EXPECT_EQ(response.content_type, "application/problem+json");
  json body = json::parse(response.body);
  EXPECT_TRUE(body.is_object());
  for (const char* required : {"type", "title", "status", "detail"}) {
    EXPECT_TRUE(body.contains(required)) << required << " in " << response.body;
  }
  for (const auto& [key, value] : body.items()) {
    EXPECT_TRUE(key == "type" || key == "title" || key == "status" || key == "detail" ||
                key == "field" || key == "instance")
        << "undeclared member " << key;
  }
  EXPECT_TRUE(body["type"].is_string());
  EXPECT_EQ(kContractTypes.count(body["type"].get<std::string>()), 1u) << body["type"];
  EXPECT_TRUE(body["title"].is_string());
  EXPECT_TRUE(body["detail"].is_string());
  EXPECT_TRUE(body["status"].is_number_integer());
  EXPECT_EQ(body["status"].get<int>(), response.status);
  EXPECT_GE(response.status, 400);
  EXPECT_LE(response.status, 599);
  if (body.contains("field")) {
    EXPECT_TRUE(body["field"].is_string());
    EXPECT_TRUE(IsJsonPointer(body["field"].get<std::string>()));
  }
  return body;
}

std::string Header(const HttpResponse& response, const char* name) {
  std::optional<std::string_view> value = FindHeader(response, name);
  return value ? std::string(*value) : "<absent>";
}

TEST(ProblemTest, EveryTypeHasContractUrnTitleAndStatus) {
  const std::pair<ProblemType, int> kinds[] = {
      {ProblemType::kMalformedJson, 400},        {ProblemType::kUnauthorized, 401},
      {ProblemType::kNotFound, 404},             {ProblemType::kMethodNotAllowed, 405},
      {ProblemType::kPayloadTooLarge, 413},      {ProblemType::kUnsupportedMediaType, 415},
      {ProblemType::kInvalidArgument, 422},      {ProblemType::kResourceLimit, 422},
      {ProblemType::kOverloaded, 503},           {ProblemType::kDeadlineExceeded, 504},
      {ProblemType::kUnavailable, 503},          {ProblemType::kInternal, 500},
      {ProblemType::kMalformedRequest, 400},     {ProblemType::kUriTooLong, 414},
      {ProblemType::kHeaderFieldsTooLarge, 431},
      {ProblemType::kQuotaExceeded, 429},        {ProblemType::kInsufficientStorage, 507}};
  std::set<std::string> seen;
  for (const auto& [type, status] : kinds) {
    EXPECT_EQ(ProblemHttpStatus(type), status);
    seen.insert(std::string(ProblemTypeUrn(type)));
    json body = CheckProblemSchema(MakeProblemResponse({type, "d", std::nullopt, std::nullopt}));
    EXPECT_EQ(body["title"], std::string(ProblemTitle(type)));
    EXPECT_FALSE(body.contains("field"));
    EXPECT_FALSE(body.contains("instance"));
  }
  EXPECT_EQ(seen, kContractTypes);
}

TEST(ProblemTest, TitlesMatchContractExamples) {
  EXPECT_EQ(ProblemTitle(ProblemType::kMalformedJson), "Malformed JSON");
  EXPECT_EQ(ProblemTitle(ProblemType::kUnauthorized), "Unauthorized");
  EXPECT_EQ(ProblemTitle(ProblemType::kNotFound), "Not found");
  EXPECT_EQ(ProblemTitle(ProblemType::kPayloadTooLarge), "Payload too large");
  EXPECT_EQ(ProblemTitle(ProblemType::kUnsupportedMediaType), "Unsupported media type");
  EXPECT_EQ(ProblemTitle(ProblemType::kInvalidArgument), "Invalid request");
  EXPECT_EQ(ProblemTitle(ProblemType::kResourceLimit), "Request too large");
  EXPECT_EQ(ProblemTitle(ProblemType::kOverloaded), "Service overloaded");
  EXPECT_EQ(ProblemTitle(ProblemType::kUnavailable), "Not ready");
  EXPECT_EQ(ProblemTitle(ProblemType::kDeadlineExceeded), "Deadline exceeded");
  EXPECT_EQ(ProblemTitle(ProblemType::kInternal), "Internal error");
  EXPECT_EQ(ProblemTitle(ProblemType::kQuotaExceeded), "Quota exceeded");
  EXPECT_EQ(ProblemTitle(ProblemType::kInsufficientStorage), "Insufficient storage");
}

TEST(ProblemTest, MalformedJsonCarriesField) {
  json body = CheckProblemSchema(MalformedJsonProblem("duplicate field", "/method/epsilon"));
  EXPECT_EQ(body["status"], 400);
  EXPECT_EQ(body["field"], "/method/epsilon");
  EXPECT_EQ(CheckProblemSchema(MalformedJsonProblem("syntax"))["field"], "");
}

TEST(ProblemTest, UnauthorizedChallenges) {
  HttpResponse missing = UnauthorizedProblem(false);
  EXPECT_EQ(CheckProblemSchema(missing)["detail"], "a valid bearer token is required");
  EXPECT_EQ(Header(missing, "WWW-Authenticate"), R"(Bearer realm="drcd")");
  HttpResponse wrong = UnauthorizedProblem(true);
  CheckProblemSchema(wrong);
  EXPECT_EQ(Header(wrong, "www-authenticate"), R"(Bearer realm="drcd", error="invalid_token")");
  // The contract's header pattern '^Bearer( |$)'.
  EXPECT_EQ(Header(wrong, "WWW-Authenticate").rfind("Bearer ", 0), 0u);
}

TEST(ProblemTest, MethodNotAllowedHasAllow) {
  HttpResponse response = MethodNotAllowedProblem("PUT", {"DELETE", "GET"});
  json body = CheckProblemSchema(response);
  EXPECT_EQ(response.status, 405);
  EXPECT_EQ(Header(response, "Allow"), "DELETE, GET");
  EXPECT_THAT(body["detail"].get<std::string>(), HasSubstr("PUT"));
}

TEST(ProblemTest, PayloadTooLargeUsesContractWording) {
  json body = CheckProblemSchema(PayloadTooLargeProblem(9437184, 8388608));
  EXPECT_EQ(body["detail"], "JSON text of 9437184 bytes exceeds the limit of 8388608 bytes");
  EXPECT_EQ(body["status"], 413);
}

TEST(ProblemTest, UnsupportedMediaTypeNamesWhatWasSent) {
  json body = CheckProblemSchema(UnsupportedMediaTypeProblem("text/plain"));
  EXPECT_EQ(body["status"], 415);
  EXPECT_THAT(body["detail"].get<std::string>(), HasSubstr("application/json"));
  EXPECT_THAT(body["detail"].get<std::string>(), HasSubstr("text/plain"));
  CheckProblemSchema(UnsupportedMediaTypeProblem(""));
}

TEST(ProblemTest, OverloadedAndNotReadyHaveRetryAfter) {
  HttpResponse full = OverloadedProblem("the queue of 64 requests is full", 2);
  EXPECT_EQ(CheckProblemSchema(full)["type"], "urn:drc:problem:overloaded");
  EXPECT_EQ(Header(full, "Retry-After"), "2");
  HttpResponse negative = OverloadedProblem("x", -5);
  EXPECT_EQ(Header(negative, "Retry-After"), "0");
  HttpResponse not_ready = NotReadyProblem("no worker is alive");
  EXPECT_EQ(CheckProblemSchema(not_ready)["type"], "urn:drc:problem:unavailable");
  EXPECT_EQ(not_ready.status, 503);
  EXPECT_EQ(Header(not_ready, "Retry-After"), "1");
}

TEST(ProblemFromStatusTest, InvalidArgumentIs422WithField) {
  HttpResponse response = ProblemFromStatus(Status::Invalid("/constraint/type", "must be one of"));
  json body = CheckProblemSchema(response);
  EXPECT_EQ(response.status, 422);
  EXPECT_EQ(body["type"], "urn:drc:problem:invalid-argument");
  EXPECT_EQ(body["field"], "/constraint/type");
  EXPECT_EQ(body["detail"], "must be one of");
  // A whole-body error still has `field` (""), the pointer of the body.
  EXPECT_EQ(CheckProblemSchema(ProblemFromStatus(Status::Invalid("", "x")))["field"], "");
}

TEST(ProblemFromStatusTest, ResourceExhaustedIsContentLimitOrQueueFull) {
  Status limit(StatusCode::kResourceExhausted, "the number of rows exceeds the limit of 10000",
               "/scenarios");
  HttpResponse content = ProblemFromStatus(limit);
  json body = CheckProblemSchema(content);
  EXPECT_EQ(content.status, 422);
  EXPECT_EQ(body["type"], "urn:drc:problem:resource-limit");
  EXPECT_EQ(body["field"], "/scenarios");
  EXPECT_EQ(Header(content, "Retry-After"), "<absent>");

  Status full(StatusCode::kResourceExhausted, "the queue of 64 requests is full");
  HttpResponse overloaded = ProblemFromStatus(full, ResourceExhaustedMeaning::kQueueFull, 3);
  EXPECT_EQ(overloaded.status, 503);
  EXPECT_EQ(CheckProblemSchema(overloaded)["type"], "urn:drc:problem:overloaded");
  EXPECT_EQ(Header(overloaded, "Retry-After"), "3");
}

TEST(ProblemFromStatusTest, RemainingCodes) {
  struct Case {
    StatusCode code;
    int status;
    const char* type;
    bool retry_after;
  };
  const Case cases[] = {
      {StatusCode::kDeadlineExceeded, 504, "urn:drc:problem:deadline-exceeded", false},
      {StatusCode::kNotFound, 404, "urn:drc:problem:not-found", false},
      {StatusCode::kUnavailable, 503, "urn:drc:problem:overloaded", true},
      {StatusCode::kCancelled, 503, "urn:drc:problem:overloaded", true},
      {StatusCode::kAborted, 503, "urn:drc:problem:overloaded", true},
      {StatusCode::kInternal, 500, "urn:drc:problem:internal", false},
      {StatusCode::kQuotaExceeded, 429, "urn:drc:problem:quota-exceeded", false},
      {StatusCode::kInsufficientStorage, 507, "urn:drc:problem:insufficient-storage", false},
      {StatusCode::kUnauthenticated, 401, "urn:drc:problem:unauthorized", false},
  };
  for (const Case& c : cases) {
    HttpResponse response = ProblemFromStatus(Status(c.code, "message of " + std::string(c.type)));
    json body = CheckProblemSchema(response);
    EXPECT_EQ(response.status, c.status) << c.type;
    EXPECT_EQ(body["type"], c.type);
    EXPECT_EQ(body["detail"], "message of " + std::string(c.type));
    EXPECT_FALSE(body.contains("field"));
    EXPECT_EQ(FindHeader(response, "Retry-After").has_value(), c.retry_after) << c.type;
  }
  // The contract's Internal example keeps the Status field.
  json internal = CheckProblemSchema(
      ProblemFromStatus(Status(StatusCode::kInternal, "the kernel majorant solve ended", "/points/0")));
  EXPECT_EQ(internal["field"], "/points/0");
  // A quota that applies to one field names it (the runs of an experiment).
  json quota = CheckProblemSchema(ProblemFromStatus(Status(StatusCode::kQuotaExceeded, "too many runs", "/runs")));
  EXPECT_EQ(quota["field"], "/runs");
  // An ok status is a caller bug, never a 2xx problem.
  EXPECT_EQ(ProblemFromStatus(Status()).status, 500);
}

TEST(ProblemTest, InvalidPointerBecomesWholeBodyAndBadUtf8IsReplaced) {
  json body = CheckProblemSchema(ProblemFromStatus(Status::Invalid("no-slash~2", "bad \xff byte")));
  EXPECT_EQ(body["field"], "");
  EXPECT_THAT(body["detail"].get<std::string>(), HasSubstr("bad "));
}

TEST(ProblemTest, JsonPointerPattern) {
  EXPECT_TRUE(IsJsonPointer(""));
  EXPECT_TRUE(IsJsonPointer("/scenarios/3/1"));
  EXPECT_TRUE(IsJsonPointer("/a~0b/c~1d"));
  EXPECT_TRUE(IsJsonPointer("/"));
  EXPECT_FALSE(IsJsonPointer("scenarios"));
  EXPECT_FALSE(IsJsonPointer("/a~2"));
  EXPECT_FALSE(IsJsonPointer("/a~"));
}

TEST(ProblemTest, InstanceIsWrittenWhenGiven) {
  json body = CheckProblemSchema(
      MakeProblemResponse({ProblemType::kNotFound, "no controller c-1", std::nullopt, "r-0123"}));
  EXPECT_EQ(body["instance"], "r-0123");
}

}  // namespace
}  // namespace drc::http
