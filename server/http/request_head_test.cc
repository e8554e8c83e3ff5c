#include "server/http/request_head.h"

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/http/problem.h"

namespace drc::http {
namespace {

using json = nlohmann::json;

RequestHeadLimits SmallLimits() {
  RequestHeadLimits limits;
  limits.max_request_line_bytes = 64;
  limits.max_field_line_bytes = 48;
  limits.max_head_bytes = 256;
  limits.max_body_bytes = 1000;
  return limits;
}

// The refusal's status, problem type and field ("<none>" when absent).
struct Refusal {
  int status;
  std::string type;
  std::string field;
};

Refusal RefusalOf(const std::string& head) {
  HeadInspection inspection = InspectRequestHead(head, SmallLimits());
  EXPECT_EQ(inspection.verdict, HeadVerdict::kRefused) << head;
  if (inspection.verdict != HeadVerdict::kRefused) return {0, "", ""};
  EXPECT_EQ(inspection.refusal.content_type, "application/problem+json");
  json body = json::parse(inspection.refusal.body);
  EXPECT_EQ(body["status"], inspection.refusal.status);
  return {inspection.refusal.status, body["type"].get<std::string>(),
          body.contains("field") ? body["field"].get<std::string>() : "<none>"};
}

TEST(RequestHeadTest, AcceptsAHeadAndReportsItsLengthAndFields) {
  const std::string head =
      "POST /v1/tighten?x=1 HTTP/1.1\r\nHost: a\r\nContent-Type:application/json \r\n"
      "Content-Length: 0012\r\n\r\n";
  const std::string buffered = head + "{\"a\":1}     GET / HTTP/1.1\r\n";
  HeadInspection inspection = InspectRequestHead(buffered, SmallLimits());
  ASSERT_EQ(inspection.verdict, HeadVerdict::kAccepted);
  EXPECT_EQ(inspection.head.method, "POST");
  EXPECT_EQ(inspection.head.target, "/v1/tighten?x=1");
  EXPECT_EQ(inspection.head.path, "/v1/tighten");
  EXPECT_EQ(inspection.head.version, "HTTP/1.1");
  EXPECT_EQ(inspection.head.head_bytes, head.size());
  EXPECT_EQ(inspection.head.headers.find("content-type")->second, "application/json");
  EXPECT_EQ(inspection.head.headers.find("content-length")->second, "0012");
  EXPECT_EQ(inspection.head.forwarded_head, head);

  HttpRequest request = RequestFromHead(inspection.head);
  EXPECT_EQ(request.method, "POST");
  EXPECT_EQ(request.path, "/v1/tighten");
  EXPECT_EQ(request.headers.count("host"), 1u);
  EXPECT_TRUE(request.body.empty());
}

TEST(RequestHeadTest, ChunkedAloneAndTeTrailersAreAccepted) {
  HeadInspection chunked = InspectRequestHead(
      "POST / HTTP/1.1\r\nTransfer-Encoding: Chunked\r\nTE: trailers\r\n\r\n", SmallLimits());
  EXPECT_EQ(chunked.verdict, HeadVerdict::kAccepted);
  // A Content-Length at the limit is fine, one byte more is not.
  EXPECT_EQ(InspectRequestHead("POST / HTTP/1.0\r\nContent-Length: 1000\r\n\r\n", SmallLimits()).verdict,
            HeadVerdict::kAccepted);
}

TEST(RequestHeadTest, RangeFieldsAreNotForwarded) {
  HeadInspection inspection = InspectRequestHead(
      "GET /v1/openapi.yaml HTTP/1.1\r\nRange: bytes=x\r\nHost: a\r\nIf-Range: y\r\n\r\n", SmallLimits());
  ASSERT_EQ(inspection.verdict, HeadVerdict::kAccepted);
  EXPECT_EQ(inspection.head.forwarded_head, "GET /v1/openapi.yaml HTTP/1.1\r\nHost: a\r\n\r\n");
}

TEST(RequestHeadTest, IncompleteUntilTheEmptyLine) {
  for (const std::string partial : {"", "GE", "GET / HTTP/1.1\r", "GET / HTTP/1.1\r\nHost: a\r\n",
                                    "GET / HTTP/1.1\r\nHost: a\r\n\r"}) {
    EXPECT_EQ(InspectRequestHead(partial, SmallLimits()).verdict, HeadVerdict::kIncomplete) << partial;
  }
}

TEST(RequestHeadTest, RequestSmugglingShapesAreRefused) {
  struct Case {
    std::string head;
    std::string field;
  };
  const Case cases[] = {
      {"POST / HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 6\r\n\r\n", "/headers/content-length"},
      {"POST / HTTP/1.1\r\nContent-Length: 5\r\ncontent-length: 5\r\n\r\n", "/headers/content-length"},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\nContent-Length: 5\r\n\r\n",
       "/headers/transfer-encoding"},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: gzip, chunked\r\n\r\n", "/headers/transfer-encoding"},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n\r\n",
       "/headers/transfer-encoding"},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: identity\r\n\r\n", "/headers/transfer-encoding"},
      {"POST / HTTP/1.1\r\nTE: gzip\r\n\r\n", "/headers/te"},
      {"POST / HTTP/1.1\r\nTE: trailers\r\nTE: deflate\r\n\r\n", "/headers/te"},
      {"POST / HTTP/1.1\r\nContent-Length: -1\r\n\r\n", "/headers/content-length"},
      {"POST / HTTP/1.1\r\nContent-Length: 1 2\r\n\r\n", "/headers/content-length"},
      {"POST / HTTP/1.1\r\nContent-Length:\r\n\r\n", "/headers/content-length"},
      {"POST / HTTP/1.1\r\nContent-Length: 0x10\r\n\r\n", "/headers/content-length"},
      {"POST / HTTP/1.1\r\nX-A: a\rb\r\n\r\n", "/headers/x-a"},
      // A header httplib would skip (bare LF) and a proxy might honour.
      {"POST / HTTP/1.1\r\nContent-Length: 5\n\r\n", "<none>"},
      {"POST / HTTP/1.1\nHost: a\r\n\r\n", "<none>"},
      // A name with a blank before the colon is another name to httplib.
      {"POST / HTTP/1.1\r\nContent-Length : 5\r\n\r\n", "<none>"},
      {"POST / HTTP/1.1\r\nHost: a\r\n folded\r\n\r\n", "<none>"},
      {"POST / HTTP/1.1\r\nno colon\r\n\r\n", "<none>"},
      {"POST / HTTP/1.1\r\n: empty name\r\n\r\n", "<none>"},
      {"GET / HTTP/2.0\r\n\r\n", "<none>"},
      {"GET  / HTTP/1.1\r\n\r\n", "<none>"},
      {"GET /\x01 HTTP/1.1\r\n\r\n", "<none>"},
      {"G(T / HTTP/1.1\r\n\r\n", "<none>"},
      {"GET /\r\n\r\n", "<none>"},
  };
  for (const Case& c : cases) {
    Refusal refusal = RefusalOf(c.head);
    EXPECT_EQ(refusal.status, 400) << c.head;
    EXPECT_EQ(refusal.type, "urn:drc:problem:malformed-request") << c.head;
    EXPECT_EQ(refusal.field, c.field) << c.head;
  }
  constexpr char kWithNul[] = "POST / HTTP/1.1\r\nX-A: a\0b\r\n\r\n";
  EXPECT_EQ(RefusalOf(std::string(kWithNul, sizeof kWithNul - 1)).field, "/headers/x-a");
}

TEST(RequestHeadTest, AnOversizedContentLengthIsRefusedFromTheHeadAlone) {
  Refusal refusal = RefusalOf("POST /v1/tighten HTTP/1.1\r\nContent-Length: 1001\r\n\r\n");
  EXPECT_EQ(refusal.status, 413);
  EXPECT_EQ(refusal.type, "urn:drc:problem:payload-too-large");

  HeadInspection huge =
      InspectRequestHead("POST /v1/tighten HTTP/1.1\r\nContent-Length: 99999999999\r\n\r\n", SmallLimits());
  ASSERT_EQ(huge.verdict, HeadVerdict::kRefused);
  EXPECT_EQ(json::parse(huge.refusal.body)["detail"],
            "JSON text of 99999999999 bytes exceeds the limit of 1000 bytes");
  // The method and path are kept for the log line.
  EXPECT_EQ(huge.head.method, "POST");
  EXPECT_EQ(huge.head.path, "/v1/tighten");

  // More digits than any size: still 413, without overflow.
  HeadInspection endless = InspectRequestHead(
      "POST / HTTP/1.1\r\nContent-Length: 0001234567890123456789012345\r\n\r\n", SmallLimits());
  ASSERT_EQ(endless.verdict, HeadVerdict::kRefused);
  EXPECT_EQ(endless.refusal.status, 413);
  EXPECT_EQ(json::parse(endless.refusal.body)["detail"],
            "a Content-Length of 25 digits exceeds the limit of 1000 bytes");
}

TEST(RequestHeadTest, SizeLimitsGive414And431EvenBeforeTheLineEnds) {
  const std::string long_target(70, 'a');
  EXPECT_EQ(RefusalOf("GET /" + long_target + " HTTP/1.1\r\n\r\n").status, 414);
  EXPECT_EQ(RefusalOf("GET /" + long_target).type, "urn:drc:problem:uri-too-long");
  // Exactly at the limit is fine: 64 bytes of request line.
  const std::string at_limit = "GET /" + std::string(64 - 14, 'a') + " HTTP/1.1";
  ASSERT_EQ(at_limit.size(), 64u);
  EXPECT_EQ(InspectRequestHead(at_limit + "\r\n\r\n", SmallLimits()).verdict, HeadVerdict::kAccepted);

  Refusal long_field = RefusalOf("GET / HTTP/1.1\r\nX-Long: " + std::string(60, 'v') + "\r\n\r\n");
  EXPECT_EQ(long_field.status, 431);
  EXPECT_EQ(long_field.type, "urn:drc:problem:header-fields-too-large");
  EXPECT_EQ(long_field.field, "/headers/x-long");
  EXPECT_EQ(RefusalOf("GET / HTTP/1.1\r\nX-Long: " + std::string(60, 'v')).status, 431);

  // Many short lines: the whole head's limit.
  std::string many = "GET / HTTP/1.1\r\n";
  while (many.size() <= 256) many += "X-Field: value\r\n";
  EXPECT_EQ(RefusalOf(many).status, 431);
  EXPECT_EQ(RefusalOf(many + "\r\n").status, 431);
}

}  // namespace
}  // namespace drc::http
