#pragma once

// The tokens of CompiledExpression's grammar (solvers/constraints/
// expression.h) and the lexer that cuts a text into them, with the error
// messages the compiler reports. Not part of drc's public API.

#include <cstddef>
#include <string>
#include <string_view>

#include "common/status.h"

namespace drc::internal {

/// Whitespace between tokens: space, \t, \n, \r, \f and \v.
bool IsExpressionSpace(char c);
/// '0'..'9'.
bool IsDecimalDigit(char c);

/// `token` in single quotes for an error message: cut after 32 bytes (with
/// "..."), bytes outside printable ASCII written as \xNN.
std::string QuoteToken(std::string_view token);

/// Whether a literal that std::from_chars rejected as out of range is too
/// large (rather than too small, which the lexer rounds to zero).
/// `literal` has the shape the lexer validated: digits [. digits]
/// [(e|E) [sign] digits], or . digits [...].
bool LiteralOverflows(std::string_view literal);

/// What a token is; kEnd marks the end of the text.
enum class ExpressionTokenKind { kNumber, kName, kPlus, kMinus, kStar, kSlash, kCaret, kOpen, kClose, kComma, kEnd };

/// One token: its kind, its 0-based byte range [begin, end) in the text and,
/// for kNumber, its value.
struct ExpressionToken {
  ExpressionTokenKind kind = ExpressionTokenKind::kEnd;
  size_t begin = 0;
  size_t end = 0;
  double number = 0;
};

/// Cuts an expression text into tokens, one Advance at a time. Names are
/// [A-Za-z_][A-Za-z0-9_]*; numbers are C's decimal floating literals without
/// suffixes; a literal below double range reads as 0, one above it is an
/// error. Holds a view of the text, which must outlive the lexer.
class ExpressionLexer {
 public:
  /// Positioned before the first token; call Advance to read it.
  explicit ExpressionLexer(std::string_view text) : text_(text) {}

  /// Reads the token after the current one (kEnd at the end of the text, and
  /// again on every later call). Fails with Error's format on a character
  /// outside the grammar, a malformed number or one beyond double range.
  Status Advance();

  /// The token Advance read last (kEnd at 0 before the first Advance).
  const ExpressionToken& token() const { return token_; }
  /// The text of `token`.
  std::string_view TokenText(const ExpressionToken& token) const {
    return text_.substr(token.begin, token.end - token.begin);
  }
  /// An invalid-argument Status with an empty field and the message
  /// "position <offset + 1>: <message>".
  Status Error(size_t offset, const std::string& message) const;
  /// The current token cannot appear here: "unexpected token 'x2'", or
  /// "unexpected end of input", at the token's position.
  Status Unexpected() const;
  /// The current token for "expected ... but found <it>": quoted, or
  /// "end of input".
  std::string Found() const;

 private:
  Status LexNumber(size_t begin);

  std::string_view text_;
  ExpressionToken token_;
};

}  // namespace drc::internal
