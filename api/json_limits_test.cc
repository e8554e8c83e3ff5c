// ParseJson's streaming limits (JsonLimits): counted while the document is
// built, so an oversized body is refused at the first value past a limit.

#include <string>

#include <gtest/gtest.h>

#include "api/json_codec.h"

namespace drc::api {
namespace {

// {"scenarios": [[0],[0],...]} with `rows` one-column rows.
std::string OneColumnRows(std::size_t rows) {
  std::string text = R"({"scenarios":[)";
  for (std::size_t i = 0; i < rows; ++i) text += i == 0 ? "[0]" : ",[0]";
  return text + "]}";
}

JsonLimits Limits(std::size_t array_items, std::size_t nodes) {
  JsonLimits limits;
  limits.max_array_items = array_items;
  limits.max_nodes = nodes;
  return limits;
}

TEST(JsonLimits, ArrayAtItsLimitIsAcceptedOneMoreNamesTheArray) {
  StatusOr<nlohmann::json> at = ParseJson(OneColumnRows(5), Limits(5, 100));
  ASSERT_TRUE(at.ok()) << at.status().ToString();
  EXPECT_EQ((*at)["scenarios"].size(), 5u);
  StatusOr<nlohmann::json> past = ParseJson(OneColumnRows(6), Limits(5, 100));
  ASSERT_FALSE(past.ok());
  EXPECT_EQ(past.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(past.status().field(), "/scenarios");
  EXPECT_EQ(past.status().message(), "has more than 5 entries");
  // The limit applies to every array, the root and scalars' arrays too.
  EXPECT_EQ(ParseJson("[1,2,3]", Limits(2, 100)).status().field(), "");
  EXPECT_EQ(ParseJson(R"({"a":[[1,2,3]]})", Limits(2, 100)).status().field(), "/a/0");
}

TEST(JsonLimits, NodesCountContainersAndMembers) {
  // {"scenarios": [...5 rows]}: the object, its member, the array, 5 rows = 8.
  EXPECT_TRUE(ParseJson(OneColumnRows(5), Limits(100, 8)).ok());
  StatusOr<nlohmann::json> past = ParseJson(OneColumnRows(5), Limits(100, 7));
  ASSERT_FALSE(past.ok());
  EXPECT_EQ(past.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(past.status().field(), "/scenarios/4") << "the row that broke the count";
  // {"a":1,"b":2,"c":3}: the object and three members.
  EXPECT_TRUE(ParseJson(R"({"a":1,"b":2,"c":3})", Limits(100, 4)).ok());
  EXPECT_EQ(ParseJson(R"({"a":1,"b":2,"c":3})", Limits(100, 3)).status().field(), "/c");
}

TEST(JsonLimits, DepthIsConfigurable) {
  auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  JsonLimits limits;
  EXPECT_FALSE(ParseJson(nested(kMaxJsonDepth + 1), limits).ok());
  limits.max_depth = kMaxJsonDepth + 1;  // the worker's: the job object wraps a request
  EXPECT_TRUE(ParseJson(nested(kMaxJsonDepth + 1), limits).ok());
  EXPECT_EQ(ParseJson(nested(kMaxJsonDepth + 2), limits).status().message(), "nesting is deeper than 129 levels");
}

TEST(JsonLimits, RequestLimitsStopMillionsOfTinyRowsEarly) {
  // 2,000,000 one-column rows (8 MB): refused at row 100001, not after 2 million.
  const std::string body = OneColumnRows(2000000);
  JsonLimits limits = kRequestJsonLimits;
  limits.max_bytes = body.size() + 1;
  StatusOr<nlohmann::json> parsed = ParseJson(body, limits);
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.status().field(), "/scenarios");
  EXPECT_EQ(parsed.status().message(), "has more than 100000 entries");
  // The largest array the model allows passes.
  limits.max_bytes = kDefaultMaxJsonBytes;
  EXPECT_TRUE(ParseJson(OneColumnRows(kMaxRequestArrayItems), limits).ok());
  // Three arrays of 100000 rows: each within the array limit, the document not.
  std::string many = "{";
  for (int key = 0; key < 3; ++key) {
    const std::string rows = OneColumnRows(kMaxRequestArrayItems);
    many += (key == 0 ? "\"" : ",\"") + std::to_string(key) + "\":" + rows.substr(rows.find('['), rows.size() - rows.find('[') - 1);
  }
  many += "}";
  limits.max_bytes = many.size() + 1;
  parsed = ParseJson(many, limits);
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(parsed.status().field().substr(0, 3), "/2/") << parsed.status().field();
}

}  // namespace
}  // namespace drc::api
