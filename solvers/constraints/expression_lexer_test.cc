#include "solvers/constraints/expression_lexer_internal.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace drc::internal {
namespace {

using Kind = ExpressionTokenKind;

// Every token of `text` up to and including kEnd; fails the test on an error.
std::vector<ExpressionToken> Tokens(std::string_view text) {
  ExpressionLexer lexer(text);
  std::vector<ExpressionToken> tokens;
  do {
    const Status status = lexer.Advance();
    EXPECT_TRUE(status.ok()) << text << ": " << status.ToString();
    if (!status.ok()) break;
    tokens.push_back(lexer.token());
  } while (lexer.token().kind != Kind::kEnd);
  return tokens;
}

// The first error Advance reports on `text`, or "ok".
std::string FirstError(std::string_view text) {
  ExpressionLexer lexer(text);
  do {
    const Status status = lexer.Advance();
    if (!status.ok()) {
      EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
      EXPECT_EQ(status.field(), "");
      return status.message();
    }
  } while (lexer.token().kind != Kind::kEnd);
  return "ok";
}

TEST(ExpressionLexer, KindsAndByteRanges) {
  const std::string text = " x1+\t2.5e3 *(xi12)/-y_2^,";
  const std::vector<ExpressionToken> tokens = Tokens(text);
  const struct {
    Kind kind;
    size_t begin, end;
  } expected[] = {
      {Kind::kName, 1, 3},   {Kind::kPlus, 3, 4},   {Kind::kNumber, 5, 10}, {Kind::kStar, 11, 12},
      {Kind::kOpen, 12, 13}, {Kind::kName, 13, 17}, {Kind::kClose, 17, 18}, {Kind::kSlash, 18, 19},
      {Kind::kMinus, 19, 20}, {Kind::kName, 20, 23}, {Kind::kCaret, 23, 24}, {Kind::kComma, 24, 25},
      {Kind::kEnd, 25, 25},
  };
  ASSERT_EQ(tokens.size(), std::size(expected));
  for (size_t i = 0; i < tokens.size(); ++i) {
    EXPECT_EQ(tokens[i].kind, expected[i].kind) << i;
    EXPECT_EQ(tokens[i].begin, expected[i].begin) << i;
    EXPECT_EQ(tokens[i].end, expected[i].end) << i;
  }
  EXPECT_EQ(tokens[2].number, 2500);
  ExpressionLexer lexer(text);
  ASSERT_TRUE(lexer.Advance().ok());
  EXPECT_EQ(lexer.TokenText(lexer.token()), "x1");
}

TEST(ExpressionLexer, EndRepeatsAndTrailingSpaceIsSkipped) {
  ExpressionLexer lexer("7 \n\r\f\v");
  EXPECT_EQ(lexer.token().kind, Kind::kEnd);  // before the first Advance
  ASSERT_TRUE(lexer.Advance().ok());
  EXPECT_EQ(lexer.token().kind, Kind::kNumber);
  EXPECT_EQ(lexer.token().number, 7);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(lexer.Advance().ok());
    EXPECT_EQ(lexer.token().kind, Kind::kEnd);
    EXPECT_EQ(lexer.token().begin, 6u);  // the text's length
    EXPECT_EQ(lexer.Found(), "end of input");
    EXPECT_EQ(lexer.Unexpected().message(), "position 7: unexpected end of input");
  }
}

TEST(ExpressionLexer, NumberLiterals) {
  const struct {
    const char* text;
    double value;
  } cases[] = {
      {"0", 0},       {"42", 42},     {"1.", 1},         {".5", 0.5},     {"1.25e2", 125},
      {"1E+2", 100},  {"5e-1", 0.5},  {"0007", 7},       {"1e-999", 0},   {"1.7976931348623157e308", 1.7976931348623157e308},
  };
  for (const auto& c : cases) {
    const std::vector<ExpressionToken> tokens = Tokens(c.text);
    ASSERT_EQ(tokens.size(), 2u) << c.text;
    EXPECT_EQ(tokens[0].kind, Kind::kNumber) << c.text;
    EXPECT_EQ(tokens[0].number, c.value) << c.text;
  }
  // A second '.' starts a new number: "1.5" then ".2".
  const std::vector<ExpressionToken> two = Tokens("1.5.2");
  ASSERT_EQ(two.size(), 3u);
  EXPECT_EQ(two[0].number, 1.5);
  EXPECT_EQ(two[1].number, 0.2);
}

TEST(ExpressionLexer, ErrorsNameThePosition) {
  EXPECT_EQ(FirstError("x1 # 2"), "position 4: unexpected character '#'");
  EXPECT_EQ(FirstError("."), "position 1: unexpected character '.'");
  EXPECT_EQ(FirstError("x1 + \x01"), "position 6: unexpected character '\\x01'");
  EXPECT_EQ(FirstError("1e"), "position 1: malformed number '1e'");
  EXPECT_EQ(FirstError("2 + 1e+ 2"), "position 5: malformed number '1e+'");
  EXPECT_EQ(FirstError("1e999"), "position 1: number '1e999' is out of range");
  EXPECT_EQ(FirstError("0.0000001e316"), "position 1: number '0.0000001e316' is out of range");
  EXPECT_EQ(FirstError("x1 + 0.0000001e-316"), "ok");
  ExpressionLexer lexer("ab");
  EXPECT_EQ(lexer.Error(4, "whatever").message(), "position 5: whatever");
  ASSERT_TRUE(lexer.Advance().ok());
  EXPECT_EQ(lexer.Found(), "'ab'");
  EXPECT_EQ(lexer.Unexpected().message(), "position 1: unexpected token 'ab'");
}

TEST(QuoteToken, CutsLongTokensAndEscapesBytes) {
  EXPECT_EQ(QuoteToken("x1"), "'x1'");
  EXPECT_EQ(QuoteToken(""), "''");
  EXPECT_EQ(QuoteToken(std::string(32, 'a')), "'" + std::string(32, 'a') + "'");
  EXPECT_EQ(QuoteToken(std::string(33, 'a')), "'" + std::string(32, 'a') + "...'");
  EXPECT_EQ(QuoteToken(std::string_view("\x00\x7f\xff~", 4)), "'\\x00\\x7f\\xff~'");
}

TEST(LiteralOverflows, TellsTooLargeFromTooSmall) {
  EXPECT_TRUE(LiteralOverflows("1e999"));
  EXPECT_TRUE(LiteralOverflows("1e309"));
  EXPECT_TRUE(LiteralOverflows("0.0000001e316"));
  EXPECT_TRUE(LiteralOverflows("123456789e300"));
  EXPECT_TRUE(LiteralOverflows("1e99999999999999999999"));  // the exponent saturates
  EXPECT_FALSE(LiteralOverflows("1e-999"));
  EXPECT_FALSE(LiteralOverflows("0.0000001e-316"));
  EXPECT_FALSE(LiteralOverflows(".1e-400"));
  EXPECT_FALSE(LiteralOverflows("1e-99999999999999999999"));
}

TEST(ExpressionLexer, SpaceAndDigitClasses) {
  for (char c : std::string(" \t\n\r\f\v")) EXPECT_TRUE(IsExpressionSpace(c)) << int(c);
  for (char c : std::string("x0_.\x01")) EXPECT_FALSE(IsExpressionSpace(c)) << int(c);
  for (char c = '0'; c <= '9'; ++c) EXPECT_TRUE(IsDecimalDigit(c));
  for (char c : std::string("a/:. ")) EXPECT_FALSE(IsDecimalDigit(c));
}

}  // namespace
}  // namespace drc::internal
