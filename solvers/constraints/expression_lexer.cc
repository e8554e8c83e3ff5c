#include "solvers/constraints/expression_lexer_internal.h"

#include <algorithm>
#include <charconv>
#include <system_error>

namespace drc::internal {

bool IsExpressionSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}
bool IsDecimalDigit(char c) { return c >= '0' && c <= '9'; }

namespace {

bool IsNameStart(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool IsNameChar(char c) { return IsNameStart(c) || IsDecimalDigit(c); }

}  // namespace

// Long tokens are cut so that the message stays readable.
std::string QuoteToken(std::string_view token) {
  constexpr size_t kMaxShown = 32;
  std::string out = "'";
  const size_t shown = std::min(token.size(), kMaxShown);
  for (size_t i = 0; i < shown; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    }
  }
  if (shown < token.size()) out += "...";
  return out + "'";
}

// order + exponent is the decimal exponent of the leading nonzero digit: a
// literal from_chars found out of range is too large exactly when it is
// positive (one too small has it hundreds below zero).
bool LiteralOverflows(std::string_view literal) {
  size_t i = 0;
  long long order = 0;
  bool found_nonzero = false;
  long long integer_digits = 0;
  while (i < literal.size() && IsDecimalDigit(literal[i])) {
    if (found_nonzero || literal[i] != '0') {
      found_nonzero = true;
      ++integer_digits;
    }
    ++i;
  }
  if (found_nonzero) {
    order = integer_digits - 1;
  } else {
    long long leading_zeros = 0;
    if (i < literal.size() && literal[i] == '.') ++i;
    while (i < literal.size() && literal[i] == '0') {
      ++leading_zeros;
      ++i;
    }
    order = -(leading_zeros + 1);
  }
  const size_t e = literal.find_first_of("eE");
  long long exponent = 0;
  if (e != std::string_view::npos) {
    size_t j = e + 1;
    bool negative = false;
    if (j < literal.size() && (literal[j] == '+' || literal[j] == '-')) negative = literal[j++] == '-';
    for (; j < literal.size(); ++j) exponent = std::min<long long>(exponent * 10 + (literal[j] - '0'), 1'000'000'000);
    if (negative) exponent = -exponent;
  }
  return order + exponent > 0;
}

Status ExpressionLexer::Error(size_t offset, const std::string& message) const {
  return Status::Invalid("", "position " + std::to_string(offset + 1) + ": " + message);
}

Status ExpressionLexer::Unexpected() const {
  if (token_.kind == ExpressionTokenKind::kEnd) return Error(token_.begin, "unexpected end of input");
  return Error(token_.begin, "unexpected token " + QuoteToken(TokenText(token_)));
}

std::string ExpressionLexer::Found() const {
  return token_.kind == ExpressionTokenKind::kEnd ? "end of input" : QuoteToken(TokenText(token_));
}

Status ExpressionLexer::Advance() {
  size_t i = token_.end;
  while (i < text_.size() && IsExpressionSpace(text_[i])) ++i;
  token_ = ExpressionToken{ExpressionTokenKind::kEnd, i, i, 0};
  if (i == text_.size()) return Status();
  const char c = text_[i];
  if (IsDecimalDigit(c) || (c == '.' && i + 1 < text_.size() && IsDecimalDigit(text_[i + 1]))) {
    return LexNumber(i);
  }
  if (IsNameStart(c)) {
    size_t end = i;
    while (end < text_.size() && IsNameChar(text_[end])) ++end;
    token_ = ExpressionToken{ExpressionTokenKind::kName, i, end, 0};
    return Status();
  }
  ExpressionTokenKind kind;
  switch (c) {
    case '+': kind = ExpressionTokenKind::kPlus; break;
    case '-': kind = ExpressionTokenKind::kMinus; break;
    case '*': kind = ExpressionTokenKind::kStar; break;
    case '/': kind = ExpressionTokenKind::kSlash; break;
    case '^': kind = ExpressionTokenKind::kCaret; break;
    case '(': kind = ExpressionTokenKind::kOpen; break;
    case ')': kind = ExpressionTokenKind::kClose; break;
    case ',': kind = ExpressionTokenKind::kComma; break;
    default: return Error(i, "unexpected character " + QuoteToken(text_.substr(i, 1)));
  }
  token_ = ExpressionToken{kind, i, i + 1, 0};
  return Status();
}

// digits [. digits] [(e|E) [+|-] digits], or . digits [...]: C's decimal
// floating literals without suffixes.
Status ExpressionLexer::LexNumber(size_t begin) {
  size_t i = begin;
  while (i < text_.size() && IsDecimalDigit(text_[i])) ++i;
  if (i < text_.size() && text_[i] == '.') {
    ++i;
    while (i < text_.size() && IsDecimalDigit(text_[i])) ++i;
  }
  if (i < text_.size() && (text_[i] == 'e' || text_[i] == 'E')) {
    ++i;
    if (i < text_.size() && (text_[i] == '+' || text_[i] == '-')) ++i;
    const size_t digits = i;
    while (i < text_.size() && IsDecimalDigit(text_[i])) ++i;
    if (i == digits) {
      return Error(begin, "malformed number " + QuoteToken(text_.substr(begin, i - begin)));
    }
  }
  const std::string_view literal = text_.substr(begin, i - begin);
  double value = 0;
  const auto [end, error] = std::from_chars(literal.data(), literal.data() + literal.size(), value,
                                            std::chars_format::general);
  if (error == std::errc::result_out_of_range) {
    if (LiteralOverflows(literal)) return Error(begin, "number " + QuoteToken(literal) + " is out of range");
    value = 0;
  } else if (error != std::errc() || end != literal.data() + literal.size()) {
    return Error(begin, "malformed number " + QuoteToken(literal));
  }
  token_ = ExpressionToken{ExpressionTokenKind::kNumber, begin, i, value};
  return Status();
}

}  // namespace drc::internal
