#include "common/json_parse.h"

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

Status ParseStatus(const std::string& text) { return ParseJson(text).status(); }

json Parse(const std::string& text) {
  StatusOr<json> parsed = ParseJson(text);
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString() << " in " << text;
  return parsed.ok() ? *parsed : json();
}

TEST(ParseJson, MalformedJsonNamesTheByte) {
  Status status = ParseStatus("[1,");
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "");
  EXPECT_THAT(status.message(), StartsWith("malformed JSON at byte 4: "));
  EXPECT_THAT(status.message(), HasSubstr("unexpected end of input"));

  EXPECT_THAT(ParseStatus(R"({"a":1} x)").message(), StartsWith("malformed JSON at byte 9: "));
  EXPECT_THAT(ParseStatus("").message(), StartsWith("malformed JSON at byte 1: "));
  EXPECT_THAT(ParseStatus("{\"a\":1,}").message(), StartsWith("malformed JSON at byte 8: "));
  EXPECT_THAT(ParseStatus("// comment\n{}").message(), StartsWith("malformed JSON at byte 1: "));
  EXPECT_THAT(ParseStatus("\"\xff\"").message(), StartsWith("malformed JSON at byte 2: "));
}

TEST(ParseJson, LongBadTokensDoNotBloatTheMessage) {
  Status status = ParseStatus("[\"" + std::string(100000, 'a'));
  EXPECT_THAT(status.message(), StartsWith("malformed JSON at byte "));
  EXPECT_LT(status.message().size(), 250u);
}

TEST(ParseJson, OversizeIsResourceExhausted) {
  std::string text = R"({"level":0.85})";
  Status status = ParseJson(text, text.size() - 1).status();
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  EXPECT_THAT(status.message(), HasSubstr("exceeds the limit of 13 bytes"));
  EXPECT_TRUE(ParseJson(text, text.size()).ok());
  // The default limit is 8 MiB.
  std::string big = "[" + std::string(kDefaultMaxJsonBytes, ' ') + "]";
  EXPECT_EQ(ParseJson(big).status().code(), StatusCode::kResourceExhausted);
}

TEST(ParseJson, OverflowingNumbersAreFieldErrors) {
  Status status = ParseStatus(R"({"scenarios":[[1,2],[3,1e999]]})");
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "/scenarios/1/1");
  EXPECT_EQ(status.message(), "must be a finite number");
  EXPECT_EQ(ParseStatus(R"({"method":{"name":"gradient","epsilon":-1e999}})").field(),
            "/method/epsilon");
  EXPECT_EQ(ParseStatus(R"({"a~b/c":1e400})").field(), "/a~0b~1c");
  status = ParseStatus("1e999");
  EXPECT_EQ(status.field(), "");
  EXPECT_EQ(status.message(), "must be a finite number");
  // Underflow is harmless: it reads as zero.
  EXPECT_EQ(Parse("[1e-999]"), json::parse("[0.0]"));
}

TEST(ParseJson, DuplicateKeysAreRejected) {
  Status status = ParseStatus(R"({"method":{"name":"gradient","epsilon":0.1,"epsilon":0.2}})");
  EXPECT_EQ(status.field(), "/method/epsilon");
  EXPECT_EQ(status.message(), "duplicate field");
  EXPECT_EQ(ParseStatus(R"([0,{"a/b":1,"a/b":2}])").field(), "/1/a~1b");
}

TEST(ParseJson, NestingIsBounded) {
  auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_TRUE(ParseJson(nested(kMaxJsonDepth)).ok());
  Status status = ParseStatus(nested(100000));
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "nesting is deeper than 128 levels");
  std::string expected_field;
  for (int i = 0; i < kMaxJsonDepth; ++i) expected_field += "/0";
  EXPECT_EQ(status.field(), expected_field);
}

TEST(JsonPointerToken, EscapesTildeThenSlash) {
  EXPECT_EQ(JsonPointerToken("a~b/c"), "a~0b~1c");
  EXPECT_EQ(JsonPointerToken("~1"), "~01");
  EXPECT_EQ(JsonPointerToken("plain"), "plain");
}

}  // namespace
}  // namespace drc
