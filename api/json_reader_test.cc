#include "api/json_reader.h"

#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "api/codec_test_support.h"

namespace drc::api::json_reader {
namespace {

using nlohmann::json;
using api::testing::Parse;

// The verdict of reading `text` with `read` under `policy`.
template <typename Read>
Status Verdict(const std::string& text, Read read, NumberPolicy policy = NumberPolicy::kFinite) {
  json document = Parse(text);
  DecodeContext context(policy);
  read(Reader(&document, "/at", &context));
  return context.status();
}

TEST(JsonReader, RangesNameTheirBounds) {
  EXPECT_EQ(kNonNegative.Message(), "must be >= 0");
  EXPECT_EQ(kPositive.Message(), "must be > 0");
  EXPECT_EQ(kOpenUnitInterval.Message(), "must be in (0, 1)");
  EXPECT_EQ(kUnitInterval.Message(), "must be in [0, 1]");
  EXPECT_EQ((Range{-1, 0.5, false, true}).Message(), "must be in [-1, 0.5)");
  EXPECT_TRUE(kUnitInterval.Contains(1));
  EXPECT_FALSE(kOpenUnitInterval.Contains(1));
  EXPECT_EQ(kPositiveInteger.Message(0), "must be >= 1");
  EXPECT_EQ((IntegerRange{INT_MIN, 12}).Message(13), "must be <= 12");
  EXPECT_EQ((IntegerRange{2, 64}).Message(65), "must be between 2 and 64");
}

TEST(JsonReader, ScalarsAreStrict) {
  double number = 0;
  EXPECT_EQ(Verdict("\"1\"", [&](const Reader& at) { at.ReadNumber(&number); }).message(), "must be a number");
  EXPECT_EQ(Verdict("-1", [&](const Reader& at) { at.ReadNumber(&number, kNonNegative); }).message(),
            "must be >= 0");
  int integer = 0;
  EXPECT_TRUE(Verdict("3.0", [&](const Reader& at) { at.ReadInteger(&integer); }).ok());
  EXPECT_EQ(integer, 3);
  EXPECT_EQ(Verdict("3.5", [&](const Reader& at) { at.ReadInteger(&integer); }).message(), "must be an integer");
  EXPECT_EQ(Verdict("1e30", [&](const Reader& at) { at.ReadInteger(&integer); }).message(),
            "must be <= 2147483647");
  EXPECT_EQ(Verdict("1e30", [&](const Reader& at) { at.ReadInteger(&integer, kPositiveInteger); }).message(),
            "must be between 1 and 2147483647");
  std::uint64_t seed = 0;
  EXPECT_TRUE(Verdict("18446744073709551615", [&](const Reader& at) { at.ReadUnsigned(&seed); }).ok());
  EXPECT_EQ(seed, UINT64_MAX);
  EXPECT_EQ(Verdict("-1", [&](const Reader& at) { at.ReadUnsigned(&seed); }).message(), "must be >= 0");
}

TEST(JsonReader, BooleansSayWhatTheirCodecSays) {
  bool flag = false;
  Status status = Verdict("1", [&](const Reader& at) { at.ReadBoolean(&flag); });
  EXPECT_EQ(status.field(), "/at");
  EXPECT_EQ(status.message(), "must be true or false");
  EXPECT_EQ(Verdict("1", [&](const Reader& at) { at.ReadBoolean(&flag, "must be a boolean"); }).message(),
            "must be a boolean");
  EXPECT_TRUE(Verdict("true", [&](const Reader& at) { at.ReadBoolean(&flag, "must be a boolean"); }).ok());
  EXPECT_TRUE(flag);
}

TEST(JsonReader, StringsAndTexts) {
  std::optional<std::string> name;
  EXPECT_EQ(Verdict("\"\"", [&](const Reader& at) { at.ReadString(&name); }).message(), "must not be empty");
  EXPECT_FALSE(name.has_value());
  EXPECT_TRUE(Verdict("\"x1\"", [&](const Reader& at) { at.ReadString(&name); }).ok());
  EXPECT_EQ(name, "x1");
  std::optional<std::string> text;
  EXPECT_TRUE(Verdict("\"\"", [&](const Reader& at) { at.ReadText(&text); }).ok());
  EXPECT_EQ(text, "");
  std::string choice;
  EXPECT_EQ(Verdict("\"c\"", [&](const Reader& at) { at.ReadEnum(&choice, {"a", "b"}); }).message(),
            "must be one of a, b");
}

TEST(JsonReader, ObjectsAreStrictAndPointersEscaped) {
  auto read = [](const Reader& at) { at.StrictObject({"a"}); };
  Status status = Verdict(R"({"a":1,"b/c~d":2})", read);
  EXPECT_EQ(status.field(), "/at/b~1c~0d");
  EXPECT_EQ(status.message(), "unknown field");
  status = Verdict("{}", [](const Reader& at) { at.Required("a"); });
  EXPECT_EQ(status.field(), "/at/a");
  EXPECT_EQ(status.message(), "is required");
  EXPECT_EQ(Verdict("[]", read).message(), "must be an object");
}

TEST(JsonReader, ArraySizes) {
  Vector numbers;
  auto read = [&](SizeRange size) { return [&, size](const Reader& at) { at.ReadNumbers(&numbers, size); }; };
  EXPECT_EQ(Verdict("[]", read(kNonEmpty)).message(), "must not be empty");
  EXPECT_EQ(Verdict("[1]", read(SizeRange{2, 3})).message(), "must have at least 2 entries");
  EXPECT_EQ(Verdict("[1,2,3,4]", read(SizeRange{2, 3})).message(), "must have at most 3 entries");
  Status status = Verdict("[1,true]", read(kAnySize));
  EXPECT_EQ(status.field(), "/at/1");
  EXPECT_EQ(status.message(), "must be a number");
  Matrix matrix;
  status = Verdict("[[1,2],[3]]", [&](const Reader& at) { at.ReadMatrix(&matrix, kNonEmpty); });
  EXPECT_EQ(status.field(), "/at/1");
  EXPECT_EQ(status.message(), "has 1 entries but row 0 has 2");
  EXPECT_TRUE(matrix.empty());
}

TEST(JsonReader, OnlyTheFirstFailureIsKeptAndLaterReadsAreNoOps) {
  double first = 0;
  double second = 7;
  Status status = Verdict(R"({"a":"x","b":2})", [&](const Reader& at) {
    at.Field("a").ReadNumber(&first);
    at.Field("b").ReadNumber(&second);
    at.Fail("a later problem");
  });
  EXPECT_EQ(status.field(), "/at/a");
  EXPECT_EQ(second, 7);
  // An absent field leaves the default.
  EXPECT_TRUE(Verdict("{}", [&](const Reader& at) { at.Field("b").ReadNumber(&second); }).ok());
  EXPECT_EQ(second, 7);
}

TEST(JsonReader, ResponsesReadNullAsNaN) {
  double number = 0;
  EXPECT_TRUE(Verdict("null", [&](const Reader& at) { at.ReadNumber(&number, kPositive); },
                      NumberPolicy::kAllowNonFinite)
                  .ok());
  EXPECT_TRUE(std::isnan(number));
  EXPECT_EQ(Verdict("null", [&](const Reader& at) { at.ReadNumber(&number); }).message(), "must be a number");
  json infinite = std::numeric_limits<double>::infinity();
  DecodeContext strict(NumberPolicy::kFinite);
  Reader(&infinite, "", &strict).ReadNumber(&number);
  EXPECT_EQ(strict.status().message(), "must be a finite number");
}

}  // namespace
}  // namespace drc::api::json_reader
