// Tests of the one-line-per-request structured log.
#include "server/http/request_log.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace drc::http {
namespace {

using json = nlohmann::json;
using ::testing::MatchesRegex;

TEST(RequestLogTest, LineIsOneJsonObjectWithTheFields) {
  RequestLogEntry entry;
  entry.timestamp = "2025-01-31T12:00:00.123Z";
  entry.request_id = "r-00ff";
  entry.method = "POST";
  entry.route = "/v1/controllers/{id}/step";
  entry.status = 200;
  entry.duration_ms = 12.3456789;
  entry.owner_fingerprint = "0123456789ab";
  entry.remote_address = "127.0.0.1:5000";
  entry.request_bytes = 17;
  entry.response_bytes = 300;
  std::string line = FormatRequestLogLine(entry);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  json parsed = json::parse(line);
  EXPECT_EQ(parsed["ts"], "2025-01-31T12:00:00.123Z");
  EXPECT_EQ(parsed["request_id"], "r-00ff");
  EXPECT_EQ(parsed["method"], "POST");
  EXPECT_EQ(parsed["route"], "/v1/controllers/{id}/step");
  EXPECT_EQ(parsed["status"], 200);
  EXPECT_DOUBLE_EQ(parsed["duration_ms"].get<double>(), 12.346);
  EXPECT_EQ(parsed["owner"], "0123456789ab");
  EXPECT_EQ(parsed["remote"], "127.0.0.1:5000");
  EXPECT_EQ(parsed["request_bytes"], 17);
  EXPECT_EQ(parsed["response_bytes"], 300);
  EXPECT_FALSE(parsed.contains("error"));
  // ts comes first, for humans reading the raw stream.
  EXPECT_EQ(line.rfind(R"({"ts":)", 0), 0u);
}

TEST(RequestLogTest, TimestampIsIsoUtcWithMilliseconds) {
  EXPECT_THAT(CurrentLogTimestamp(),
              MatchesRegex(R"([0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}\.[0-9]{3}Z)"));
  RequestLogEntry entry;
  EXPECT_FALSE(json::parse(FormatRequestLogLine(entry))["ts"].get<std::string>().empty());
}

TEST(RequestLogTest, OptionalFieldsAndHostileText) {
  RequestLogEntry entry;
  entry.method = "GET";
  entry.route = "unmatched";
  entry.status = 500;
  entry.error = "boom \"quoted\"\nsecond line \xff";
  std::string line = FormatRequestLogLine(entry);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  json parsed = json::parse(line);
  EXPECT_FALSE(parsed.contains("owner"));
  EXPECT_FALSE(parsed.contains("remote"));
  EXPECT_THAT(parsed["error"].get<std::string>(), ::testing::HasSubstr("second line"));
}

TEST(RequestLoggerTest, WritesToTheSinkAndSurvivesAThrowingSink) {
  std::vector<std::string> lines;
  RequestLogger logger([&lines](std::string_view line) { lines.emplace_back(line); });
  RequestLogEntry entry;
  entry.request_id = "r-1";
  logger.Log(entry);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(json::parse(lines[0])["request_id"], "r-1");

  RequestLogger throwing([](std::string_view) { throw std::runtime_error("disk full"); });
  EXPECT_NO_THROW(throwing.Log(entry));
}

}  // namespace
}  // namespace drc::http
