#include "solvers/constraints/expression.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <charconv>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

namespace drc {
namespace {

// ---------------------------------------------------------------------------
// Scalar arithmetic on double and on nested AutoDiff.
//
// Eigen's own AutoDiffScalar operators are not used: for nested scalars abs,
// atan and pow do not compile, and the binary operators rely on
// make_coherent, which resizes empty derivative vectors through const
// references and silently does nothing when both sides are unevaluated
// expressions, so mixing a constant (empty derivatives) with a seeded value
// several levels deep can produce size mismatches. Here every level is
// written out with the chain rule and an empty derivative vector means zero.
// ---------------------------------------------------------------------------

template <typename S>
using Dual = Eigen::AutoDiffScalar<VectorX<S>>;

double Add(double a, double b) { return a + b; }
double Subtract(double a, double b) { return a - b; }
double Multiply(double a, double b) { return a * b; }
double Divide(double a, double b) { return a / b; }
double Negate(double a) { return -a; }
double Scale(double a, double factor) { return a * factor; }
double AddConstant(double a, double constant) { return a + constant; }
double Reciprocal(double a) { return 1.0 / a; }
double Exp(double a) { return std::exp(a); }
double Log(double a) { return std::log(a); }
double Sqrt(double a) { return std::sqrt(a); }
double Abs(double a) { return std::abs(a); }
double Sin(double a) { return std::sin(a); }
double Cos(double a) { return std::cos(a); }
double Tan(double a) { return std::tan(a); }
double Tanh(double a) { return std::tanh(a); }
double Sinh(double a) { return std::sinh(a); }
double Cosh(double a) { return std::cosh(a); }
double Atan(double a) { return std::atan(a); }
double Pow(double a, double b) { return std::pow(a, b); }
double PowConstant(double a, double exponent) { return std::pow(a, exponent); }

template <typename S> Dual<S> Add(const Dual<S>& a, const Dual<S>& b);
template <typename S> Dual<S> Subtract(const Dual<S>& a, const Dual<S>& b);
template <typename S> Dual<S> Multiply(const Dual<S>& a, const Dual<S>& b);
template <typename S> Dual<S> Divide(const Dual<S>& a, const Dual<S>& b);
template <typename S> Dual<S> Negate(const Dual<S>& a);
template <typename S> Dual<S> Scale(const Dual<S>& a, double factor);
template <typename S> Dual<S> AddConstant(const Dual<S>& a, double constant);
template <typename S> Dual<S> Reciprocal(const Dual<S>& a);
template <typename S> Dual<S> Exp(const Dual<S>& a);
template <typename S> Dual<S> Log(const Dual<S>& a);
template <typename S> Dual<S> Sqrt(const Dual<S>& a);
template <typename S> Dual<S> Abs(const Dual<S>& a);
template <typename S> Dual<S> Sin(const Dual<S>& a);
template <typename S> Dual<S> Cos(const Dual<S>& a);
template <typename S> Dual<S> Tan(const Dual<S>& a);
template <typename S> Dual<S> Tanh(const Dual<S>& a);
template <typename S> Dual<S> Sinh(const Dual<S>& a);
template <typename S> Dual<S> Cosh(const Dual<S>& a);
template <typename S> Dual<S> Atan(const Dual<S>& a);
template <typename S> Dual<S> Pow(const Dual<S>& a, const Dual<S>& b);
template <typename S> Dual<S> PowConstant(const Dual<S>& a, double exponent);

// Derivative-vector helpers; an empty vector stands for zeros of any size.

template <typename S>
VectorX<S> ScaledBy(const VectorX<S>& derivatives, const S& factor) {
  VectorX<S> out(derivatives.size());
  for (Eigen::Index j = 0; j < derivatives.size(); ++j) out[j] = Multiply(derivatives[j], factor);
  return out;
}

template <typename S>
VectorX<S> ScaledByConstant(const VectorX<S>& derivatives, double factor) {
  VectorX<S> out(derivatives.size());
  for (Eigen::Index j = 0; j < derivatives.size(); ++j) out[j] = Scale(derivatives[j], factor);
  return out;
}

template <typename S>
VectorX<S> Negated(const VectorX<S>& derivatives) {
  VectorX<S> out(derivatives.size());
  for (Eigen::Index j = 0; j < derivatives.size(); ++j) out[j] = Negate(derivatives[j]);
  return out;
}

// p + sign * q, elementwise, with a missing entry meaning zero.
template <typename S>
VectorX<S> Combined(const VectorX<S>& p, const VectorX<S>& q, bool subtract) {
  if (q.size() == 0) return p;
  if (p.size() == 0) return subtract ? Negated(q) : q;
  const Eigen::Index size = std::max(p.size(), q.size());
  VectorX<S> out(size);
  for (Eigen::Index j = 0; j < size; ++j) {
    if (j >= q.size()) {
      out[j] = p[j];
    } else if (j >= p.size()) {
      out[j] = subtract ? Negate(q[j]) : q[j];
    } else {
      out[j] = subtract ? Subtract(p[j], q[j]) : Add(p[j], q[j]);
    }
  }
  return out;
}

template <typename S>
Dual<S> Make(const S& value, const VectorX<S>& derivatives) {
  return Dual<S>(value, derivatives);
}

// f(a) given f(a.value()) and f'(a.value()).
template <typename S>
Dual<S> Chain(const Dual<S>& a, const S& value, const S& slope) {
  return Make(value, ScaledBy(a.derivatives(), slope));
}

template <typename S>
Dual<S> Add(const Dual<S>& a, const Dual<S>& b) {
  return Make(Add(a.value(), b.value()), Combined(a.derivatives(), b.derivatives(), false));
}

template <typename S>
Dual<S> Subtract(const Dual<S>& a, const Dual<S>& b) {
  return Make(Subtract(a.value(), b.value()), Combined(a.derivatives(), b.derivatives(), true));
}

template <typename S>
Dual<S> Multiply(const Dual<S>& a, const Dual<S>& b) {
  return Make(Multiply(a.value(), b.value()),
              Combined(ScaledBy(a.derivatives(), b.value()), ScaledBy(b.derivatives(), a.value()), false));
}

// (a/b)' = (a' - (a/b) b') / b keeps the value an exact quotient.
template <typename S>
Dual<S> Divide(const Dual<S>& a, const Dual<S>& b) {
  const S quotient = Divide(a.value(), b.value());
  const VectorX<S> numerator =
      Combined(a.derivatives(), ScaledBy(b.derivatives(), quotient), true);
  return Make(quotient, ScaledBy(numerator, Reciprocal(b.value())));
}

template <typename S>
Dual<S> Negate(const Dual<S>& a) {
  return Make(Negate(a.value()), Negated(a.derivatives()));
}

template <typename S>
Dual<S> Scale(const Dual<S>& a, double factor) {
  return Make(Scale(a.value(), factor), ScaledByConstant(a.derivatives(), factor));
}

template <typename S>
Dual<S> AddConstant(const Dual<S>& a, double constant) {
  return Make(AddConstant(a.value(), constant), a.derivatives());
}

template <typename S>
Dual<S> Reciprocal(const Dual<S>& a) {
  const S inverse = Reciprocal(a.value());
  return Chain(a, inverse, Negate(Multiply(inverse, inverse)));
}

template <typename S>
Dual<S> Exp(const Dual<S>& a) {
  const S value = Exp(a.value());
  return Chain(a, value, value);
}

template <typename S>
Dual<S> Log(const Dual<S>& a) {
  return Chain(a, Log(a.value()), Reciprocal(a.value()));
}

template <typename S>
Dual<S> Sqrt(const Dual<S>& a) {
  const S root = Sqrt(a.value());
  return Chain(a, root, Scale(Reciprocal(root), 0.5));
}

template <typename S>
Dual<S> Abs(const Dual<S>& a) {
  return ValueOf(a) < 0 ? Negate(a) : a;
}

template <typename S>
Dual<S> Sin(const Dual<S>& a) {
  return Chain(a, Sin(a.value()), Cos(a.value()));
}

template <typename S>
Dual<S> Cos(const Dual<S>& a) {
  return Chain(a, Cos(a.value()), Negate(Sin(a.value())));
}

// tan' = 1 + tan^2 and tanh' = 1 - tanh^2 reuse the value already computed.
template <typename S>
Dual<S> Tan(const Dual<S>& a) {
  const S value = Tan(a.value());
  return Chain(a, value, AddConstant(Multiply(value, value), 1.0));
}

template <typename S>
Dual<S> Tanh(const Dual<S>& a) {
  const S value = Tanh(a.value());
  return Chain(a, value, AddConstant(Negate(Multiply(value, value)), 1.0));
}

template <typename S>
Dual<S> Sinh(const Dual<S>& a) {
  return Chain(a, Sinh(a.value()), Cosh(a.value()));
}

template <typename S>
Dual<S> Cosh(const Dual<S>& a) {
  return Chain(a, Cosh(a.value()), Sinh(a.value()));
}

template <typename S>
Dual<S> Atan(const Dual<S>& a) {
  return Chain(a, Atan(a.value()), Reciprocal(AddConstant(Multiply(a.value(), a.value()), 1.0)));
}

// The value comes from std::pow at the innermost level, so it agrees with
// the double evaluation; d/db = log(a) a^b is NaN for a < 0.
template <typename S>
Dual<S> Pow(const Dual<S>& a, const Dual<S>& b) {
  const S value = Pow(a.value(), b.value());
  const S slope_in_base = Multiply(b.value(), Pow(a.value(), AddConstant(b.value(), -1.0)));
  const S slope_in_exponent = Multiply(Log(a.value()), value);
  return Make(value, Combined(ScaledBy(a.derivatives(), slope_in_base),
                              ScaledBy(b.derivatives(), slope_in_exponent), false));
}

// The exponent stays a double all the way down, so integer exponents keep
// working for negative bases at every derivative order. Exponent 0 stops
// the recursion: its slope is an exact zero, not 0 * a^-1 (NaN at a = 0).
template <typename S>
Dual<S> PowConstant(const Dual<S>& a, double exponent) {
  const S value = PowConstant(a.value(), exponent);
  if (exponent == 0) return Chain(a, value, Scale(a.value(), 0.0));
  return Chain(a, value, Scale(PowConstant(a.value(), exponent - 1), exponent));
}

// A zero with the derivative structure of `shape` at every level.
inline double ZeroLike(double) { return 0; }
template <typename S>
Dual<S> ZeroLike(const Dual<S>& shape) {
  VectorX<S> derivatives(shape.derivatives().size());
  for (Eigen::Index j = 0; j < derivatives.size(); ++j) derivatives[j] = ZeroLike(shape.derivatives()[j]);
  return Make(ZeroLike(shape.value()), derivatives);
}

// Fills derivative vectors that are empty in `value` (constant parts) with
// zeros shaped like `shape`, so that callers may index the result's
// derivatives as they seeded them even when the formula ignores its inputs
// (`3`, or a min/max that picks a constant).
inline void PadLike(double&, double) {}
template <typename S>
void PadLike(Dual<S>& value, const Dual<S>& shape) {
  PadLike(value.value(), shape.value());
  VectorX<S>& derivatives = value.derivatives();
  if (derivatives.size() == 0 && shape.derivatives().size() > 0) {
    derivatives.resize(shape.derivatives().size());
    for (Eigen::Index j = 0; j < derivatives.size(); ++j) derivatives[j] = ZeroLike(shape.derivatives()[j]);
  } else if (derivatives.size() == shape.derivatives().size()) {
    for (Eigen::Index j = 0; j < derivatives.size(); ++j) PadLike(derivatives[j], shape.derivatives()[j]);
  }
}

// The NaN checks make min/max propagate NaN instead of hiding it.
template <typename T>
T Min(const T& a, const T& b) {
  if (std::isnan(ValueOf(a))) return a;
  if (std::isnan(ValueOf(b))) return b;
  return ValueOf(b) < ValueOf(a) ? b : a;
}

template <typename T>
T Max(const T& a, const T& b) {
  if (std::isnan(ValueOf(a))) return a;
  if (std::isnan(ValueOf(b))) return b;
  return ValueOf(b) > ValueOf(a) ? b : a;
}

// ---------------------------------------------------------------------------
// Lexing helpers.
// ---------------------------------------------------------------------------

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }
bool IsNameStart(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool IsNameChar(char c) { return IsNameStart(c) || IsDigit(c); }

// Quoted for an error message; long tokens are cut so that the message stays
// readable, bytes outside printable ASCII are escaped.
std::string Quote(std::string_view token) {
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

// Whether a literal that std::from_chars rejected as out of range is too
// large (rather than too small, which we round to zero). `literal` has the
// validated shape digits [. digits] [e [sign] digits].
bool LiteralOverflows(std::string_view literal) {
  size_t i = 0;
  long long order = 0;
  bool found_nonzero = false;
  long long integer_digits = 0;
  while (i < literal.size() && IsDigit(literal[i])) {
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

struct FunctionInfo {
  std::string_view name;
  int arity;
  int opcode;  // CompiledExpression::Opcode, which is private
};

}  // namespace

// ---------------------------------------------------------------------------
// Recursive-descent compiler emitting postfix code, folding constants as it
// goes: a constant operand is always exactly one trailing kConstant, so
// folding pops the operands' pushes and pushes the result.
// ---------------------------------------------------------------------------

class CompiledExpression::Compiler {
 public:
  Compiler(std::string_view text, int num_x, int num_xi, const ExpressionLimits& limits)
      : text_(text), num_x_(num_x), num_xi_(num_xi), limits_(limits) {}

  StatusOr<CompiledExpression> Compile() {
    if (num_x_ < 0 || num_xi_ < 0) {
      return Status::Invalid("", "variable counts must be non-negative (n = " + std::to_string(num_x_) +
                                     ", m = " + std::to_string(num_xi_) + ")");
    }
    if (text_.size() > static_cast<size_t>(std::max(limits_.max_length, 0))) {
      return Status::Invalid("", "expression is longer than " + std::to_string(limits_.max_length) +
                                     " characters");
    }
    if (std::all_of(text_.begin(), text_.end(), IsSpace)) return Status::Invalid("", "expression is empty");
    DRC_RETURN_IF_ERROR(Advance());
    size_t start = 0;
    DRC_RETURN_IF_ERROR(ParseExpression(start));
    if (token_.kind != TokenKind::kEnd) return Unexpected();
    return Finish();
  }

 private:
  enum class TokenKind { kNumber, kName, kPlus, kMinus, kStar, kSlash, kCaret, kOpen, kClose, kComma, kEnd };
  struct Token {
    TokenKind kind = TokenKind::kEnd;
    size_t begin = 0;
    size_t end = 0;
    double number = 0;
  };
  // Before pooling, instructions carry their constant inline.
  struct Pending {
    Opcode opcode;
    int32_t index = 0;
    double constant = 0;
  };

  static const FunctionInfo* FindFunction(std::string_view name) {
    static constexpr std::array<FunctionInfo, 14> kFunctions = {{
        {"exp", 1, static_cast<int>(Opcode::kExp)},   {"log", 1, static_cast<int>(Opcode::kLog)},
        {"sqrt", 1, static_cast<int>(Opcode::kSqrt)}, {"abs", 1, static_cast<int>(Opcode::kAbs)},
        {"sin", 1, static_cast<int>(Opcode::kSin)},   {"cos", 1, static_cast<int>(Opcode::kCos)},
        {"tan", 1, static_cast<int>(Opcode::kTan)},   {"tanh", 1, static_cast<int>(Opcode::kTanh)},
        {"sinh", 1, static_cast<int>(Opcode::kSinh)}, {"cosh", 1, static_cast<int>(Opcode::kCosh)},
        {"atan", 1, static_cast<int>(Opcode::kAtan)}, {"pow", 2, static_cast<int>(Opcode::kPow)},
        {"min", 2, static_cast<int>(Opcode::kMin)},   {"max", 2, static_cast<int>(Opcode::kMax)},
    }};
    for (const FunctionInfo& f : kFunctions) {
      if (f.name == name) return &f;
    }
    return nullptr;
  }

  std::string_view TokenText(const Token& token) const {
    return text_.substr(token.begin, token.end - token.begin);
  }
  std::string Position(size_t offset) const { return "position " + std::to_string(offset + 1) + ": "; }
  std::string Found() const {
    return token_.kind == TokenKind::kEnd ? "end of input" : Quote(TokenText(token_));
  }
  Status Error(size_t offset, const std::string& message) const {
    return Status::Invalid("", Position(offset) + message);
  }
  // The current token cannot appear here.
  Status Unexpected() const {
    if (token_.kind == TokenKind::kEnd) return Error(token_.begin, "unexpected end of input");
    return Error(token_.begin, "unexpected token " + Quote(TokenText(token_)));
  }

  Status Advance() {
    size_t i = token_.end;
    while (i < text_.size() && IsSpace(text_[i])) ++i;
    token_ = Token{TokenKind::kEnd, i, i, 0};
    if (i == text_.size()) return Status();
    const char c = text_[i];
    if (IsDigit(c) || (c == '.' && i + 1 < text_.size() && IsDigit(text_[i + 1]))) return LexNumber(i);
    if (IsNameStart(c)) {
      size_t end = i;
      while (end < text_.size() && IsNameChar(text_[end])) ++end;
      token_ = Token{TokenKind::kName, i, end, 0};
      return Status();
    }
    TokenKind kind;
    switch (c) {
      case '+': kind = TokenKind::kPlus; break;
      case '-': kind = TokenKind::kMinus; break;
      case '*': kind = TokenKind::kStar; break;
      case '/': kind = TokenKind::kSlash; break;
      case '^': kind = TokenKind::kCaret; break;
      case '(': kind = TokenKind::kOpen; break;
      case ')': kind = TokenKind::kClose; break;
      case ',': kind = TokenKind::kComma; break;
      default: return Error(i, "unexpected character " + Quote(text_.substr(i, 1)));
    }
    token_ = Token{kind, i, i + 1, 0};
    return Status();
  }

  // digits [. digits] [(e|E) [+|-] digits], or . digits [...]: C's decimal
  // floating literals without suffixes.
  Status LexNumber(size_t begin) {
    size_t i = begin;
    while (i < text_.size() && IsDigit(text_[i])) ++i;
    if (i < text_.size() && text_[i] == '.') {
      ++i;
      while (i < text_.size() && IsDigit(text_[i])) ++i;
    }
    if (i < text_.size() && (text_[i] == 'e' || text_[i] == 'E')) {
      ++i;
      if (i < text_.size() && (text_[i] == '+' || text_[i] == '-')) ++i;
      const size_t digits = i;
      while (i < text_.size() && IsDigit(text_[i])) ++i;
      if (i == digits) {
        return Error(begin, "malformed number " + Quote(text_.substr(begin, i - begin)));
      }
    }
    const std::string_view literal = text_.substr(begin, i - begin);
    double value = 0;
    const auto [end, error] = std::from_chars(literal.data(), literal.data() + literal.size(), value,
                                              std::chars_format::general);
    if (error == std::errc::result_out_of_range) {
      if (LiteralOverflows(literal)) return Error(begin, "number " + Quote(literal) + " is out of range");
      value = 0;
    } else if (error != std::errc() || end != literal.data() + literal.size()) {
      return Error(begin, "malformed number " + Quote(literal));
    }
    token_ = Token{TokenKind::kNumber, begin, i, value};
    return Status();
  }

  Status CountNode() {
    if (++nodes_ > limits_.max_nodes) {
      return Status::Invalid("", "expression has more than " + std::to_string(limits_.max_nodes) + " nodes");
    }
    return Status();
  }
  Status Enter() {
    if (++depth_ > limits_.max_depth) {
      return Status::Invalid("", "expression nests deeper than " + std::to_string(limits_.max_depth));
    }
    return Status();
  }
  void Leave() { --depth_; }

  bool IsConstantAt(size_t start, size_t end) const {
    return end == start + 1 && code_[start].opcode == Opcode::kConstant;
  }
  void EmitConstant(double value) { code_.push_back(Pending{Opcode::kConstant, 0, value}); }

  static double Fold(Opcode opcode, double a, double b) {
    switch (opcode) {
      case Opcode::kAdd: return Add(a, b);
      case Opcode::kSubtract: return Subtract(a, b);
      case Opcode::kMultiply: return Multiply(a, b);
      case Opcode::kDivide: return Divide(a, b);
      case Opcode::kNegate: return Negate(a);
      case Opcode::kPow: return Pow(a, b);
      case Opcode::kExp: return Exp(a);
      case Opcode::kLog: return Log(a);
      case Opcode::kSqrt: return Sqrt(a);
      case Opcode::kAbs: return Abs(a);
      case Opcode::kSin: return Sin(a);
      case Opcode::kCos: return Cos(a);
      case Opcode::kTan: return Tan(a);
      case Opcode::kTanh: return Tanh(a);
      case Opcode::kSinh: return Sinh(a);
      case Opcode::kCosh: return Cosh(a);
      case Opcode::kAtan: return Atan(a);
      case Opcode::kMin: return Min(a, b);
      case Opcode::kMax: return Max(a, b);
      default: break;
    }
    assert(false && "not a foldable opcode");
    return 0;
  }

  // Code for the operand starting at `start` is on the end of code_.
  void EmitUnary(Opcode opcode, size_t start) {
    if (IsConstantAt(start, code_.size())) {
      code_.back().constant = Fold(opcode, code_.back().constant, 0);
      return;
    }
    code_.push_back(Pending{opcode});
  }

  // The left operand's code starts at `left`, the right one's at `right`.
  void EmitBinary(Opcode opcode, size_t left, size_t right) {
    const bool left_constant = IsConstantAt(left, right);
    const bool right_constant = IsConstantAt(right, code_.size());
    if (left_constant && right_constant) {
      const double value = Fold(opcode, code_[left].constant, code_[right].constant);
      code_.resize(left);
      EmitConstant(value);
      return;
    }
    if (opcode == Opcode::kPow && right_constant) {
      const double exponent = code_.back().constant;
      code_.back() = Pending{Opcode::kPowConstant, 0, exponent};
      return;
    }
    code_.push_back(Pending{opcode});
  }

  // expression := term (('+' | '-') term)*
  Status ParseExpression(size_t& start) {
    start = code_.size();
    size_t ignored = 0;
    DRC_RETURN_IF_ERROR(ParseTerm(ignored));
    while (token_.kind == TokenKind::kPlus || token_.kind == TokenKind::kMinus) {
      const Opcode opcode = token_.kind == TokenKind::kPlus ? Opcode::kAdd : Opcode::kSubtract;
      DRC_RETURN_IF_ERROR(CountNode());
      DRC_RETURN_IF_ERROR(Advance());
      size_t right = 0;
      DRC_RETURN_IF_ERROR(ParseTerm(right));
      EmitBinary(opcode, start, right);
    }
    return Status();
  }

  // term := unary (('*' | '/') unary)*
  Status ParseTerm(size_t& start) {
    start = code_.size();
    size_t ignored = 0;
    DRC_RETURN_IF_ERROR(ParseUnary(ignored));
    while (token_.kind == TokenKind::kStar || token_.kind == TokenKind::kSlash) {
      const Opcode opcode = token_.kind == TokenKind::kStar ? Opcode::kMultiply : Opcode::kDivide;
      DRC_RETURN_IF_ERROR(CountNode());
      DRC_RETURN_IF_ERROR(Advance());
      size_t right = 0;
      DRC_RETURN_IF_ERROR(ParseUnary(right));
      EmitBinary(opcode, start, right);
    }
    return Status();
  }

  // unary := ('+' | '-') unary | power
  Status ParseUnary(size_t& start) {
    start = code_.size();
    if (token_.kind != TokenKind::kPlus && token_.kind != TokenKind::kMinus) return ParsePower(start);
    const bool negate = token_.kind == TokenKind::kMinus;
    if (negate) DRC_RETURN_IF_ERROR(CountNode());
    DRC_RETURN_IF_ERROR(Advance());
    DRC_RETURN_IF_ERROR(Enter());
    size_t operand = 0;
    DRC_RETURN_IF_ERROR(ParseUnary(operand));
    Leave();
    if (negate) EmitUnary(Opcode::kNegate, operand);
    return Status();
  }

  // power := primary ('^' unary)?; the exponent being a unary makes '^'
  // right-associative and lets it take a sign (2^-1).
  Status ParsePower(size_t& start) {
    DRC_RETURN_IF_ERROR(ParsePrimary(start));
    if (token_.kind != TokenKind::kCaret) return Status();
    DRC_RETURN_IF_ERROR(CountNode());
    DRC_RETURN_IF_ERROR(Advance());
    DRC_RETURN_IF_ERROR(Enter());
    size_t exponent = 0;
    DRC_RETURN_IF_ERROR(ParseUnary(exponent));
    Leave();
    EmitBinary(Opcode::kPow, start, exponent);
    return Status();
  }

  // primary := number | 'pi' | variable | function '(' arguments ')' | '(' expression ')'
  Status ParsePrimary(size_t& start) {
    start = code_.size();
    switch (token_.kind) {
      case TokenKind::kNumber:
        DRC_RETURN_IF_ERROR(CountNode());
        EmitConstant(token_.number);
        return Advance();
      case TokenKind::kName:
        return ParseName();
      case TokenKind::kOpen: {
        DRC_RETURN_IF_ERROR(Advance());
        DRC_RETURN_IF_ERROR(Enter());
        size_t inner = 0;
        DRC_RETURN_IF_ERROR(ParseExpression(inner));
        Leave();
        if (token_.kind != TokenKind::kClose) return Error(token_.begin, "expected ')' but found " + Found());
        return Advance();
      }
      default:
        return Unexpected();
    }
  }

  Status ParseName() {
    const Token name_token = token_;
    const std::string_view name = TokenText(name_token);
    if (name == "pi") {
      DRC_RETURN_IF_ERROR(CountNode());
      EmitConstant(std::numbers::pi);
      return Advance();
    }
    if (const FunctionInfo* function = FindFunction(name)) return ParseCall(*function, name_token);
    const bool is_xi = name.size() > 2 && name.substr(0, 2) == "xi";
    const bool is_x = !is_xi && name.size() > 1 && name[0] == 'x';
    const std::string_view digits = name.substr(is_xi ? 2 : 1);
    const bool numbered = (is_x || is_xi) && std::all_of(digits.begin(), digits.end(), IsDigit) &&
                          (digits.size() == 1 || digits[0] != '0');
    if (!numbered) return Error(name_token.begin, "unknown name " + Quote(name));
    const int count = is_xi ? num_xi_ : num_x_;
    int index = 0;
    if (digits.size() <= 9) (void)std::from_chars(digits.data(), digits.data() + digits.size(), index);
    if (digits.size() > 9 || index < 1 || index > count) {
      return Error(name_token.begin, "index " + std::string(digits) + " of " + (is_xi ? "xi" : "x") +
                                         " is out of range (" + (is_xi ? "m" : "n") + " = " +
                                         std::to_string(count) + ")");
    }
    DRC_RETURN_IF_ERROR(CountNode());
    code_.push_back(Pending{is_xi ? Opcode::kXi : Opcode::kX, index - 1, 0});
    int& largest = is_xi ? max_xi_index_ : max_x_index_;
    largest = std::max(largest, index);
    return Advance();
  }

  Status ParseCall(const FunctionInfo& function, const Token& name_token) {
    DRC_RETURN_IF_ERROR(Advance());
    if (token_.kind != TokenKind::kOpen) {
      return Error(token_.begin, "expected '(' after " + Quote(function.name) + " but found " + Found());
    }
    DRC_RETURN_IF_ERROR(Advance());
    DRC_RETURN_IF_ERROR(Enter());
    std::vector<size_t> arguments;
    if (token_.kind != TokenKind::kClose) {
      while (true) {
        size_t argument = 0;
        DRC_RETURN_IF_ERROR(ParseExpression(argument));
        arguments.push_back(argument);
        if (token_.kind == TokenKind::kClose) break;
        if (token_.kind != TokenKind::kComma) {
          return Error(token_.begin, "expected ',' or ')' but found " + Found());
        }
        DRC_RETURN_IF_ERROR(Advance());
      }
    }
    Leave();
    if (static_cast<int>(arguments.size()) != function.arity) {
      return Error(name_token.begin, "function " + Quote(function.name) + " takes " +
                                         std::to_string(function.arity) +
                                         (function.arity == 1 ? " argument" : " arguments") + ", got " +
                                         std::to_string(arguments.size()));
    }
    DRC_RETURN_IF_ERROR(CountNode());
    const Opcode opcode = static_cast<Opcode>(function.opcode);
    if (function.arity == 1) {
      EmitUnary(opcode, arguments[0]);
    } else {
      EmitBinary(opcode, arguments[0], arguments[1]);
    }
    return Advance();
  }

  // Pools the constants (bitwise, so -0.0 stays distinct from 0.0) and sizes
  // the evaluation stack.
  CompiledExpression Finish() {
    CompiledExpression out;
    out.max_x_index_ = max_x_index_;
    out.max_xi_index_ = max_xi_index_;
    out.program_.reserve(code_.size());
    int depth = 0;
    for (const Pending& pending : code_) {
      int32_t operand = pending.index;
      if (pending.opcode == Opcode::kConstant || pending.opcode == Opcode::kPowConstant) {
        const auto same = [&](double c) {
          return std::bit_cast<uint64_t>(c) == std::bit_cast<uint64_t>(pending.constant);
        };
        auto found = std::find_if(out.constants_.begin(), out.constants_.end(), same);
        if (found == out.constants_.end()) {
          out.constants_.push_back(pending.constant);
          found = out.constants_.end() - 1;
        }
        operand = static_cast<int32_t>(found - out.constants_.begin());
      }
      out.program_.push_back(Instruction{pending.opcode, operand});
      switch (pending.opcode) {
        case Opcode::kConstant:
        case Opcode::kX:
        case Opcode::kXi: ++depth; break;
        case Opcode::kAdd:
        case Opcode::kSubtract:
        case Opcode::kMultiply:
        case Opcode::kDivide:
        case Opcode::kPow:
        case Opcode::kMin:
        case Opcode::kMax: --depth; break;
        default: break;
      }
      out.max_stack_ = std::max(out.max_stack_, depth);
    }
    assert(depth == 1);
    return out;
  }

  std::string_view text_;
  int num_x_;
  int num_xi_;
  ExpressionLimits limits_;
  Token token_;
  std::vector<Pending> code_;
  int nodes_ = 0;
  int depth_ = 0;
  int max_x_index_ = 0;
  int max_xi_index_ = 0;
};

StatusOr<CompiledExpression> CompiledExpression::Compile(std::string_view text, int num_x, int num_xi,
                                                         const ExpressionLimits& limits) {
  return Compiler(text, num_x, num_xi, limits).Compile();
}

template <typename T>
T CompiledExpression::Run(const VectorX<T>& x, const VectorX<T>& xi, T* stack) const {
  int top = 0;  // number of values on the stack
  for (const Instruction& instruction : program_) {
    const Opcode opcode = instruction.opcode;
    if (opcode == Opcode::kConstant) {
      stack[top++] = Constant<T>(constants_[instruction.operand]);
      continue;
    }
    if (opcode == Opcode::kX || opcode == Opcode::kXi) {
      stack[top++] = (opcode == Opcode::kX ? x : xi)[instruction.operand];
      continue;
    }
    T& last = stack[top - 1];
    switch (opcode) {
      case Opcode::kNegate: last = Negate(last); continue;
      case Opcode::kPowConstant: last = PowConstant(last, constants_[instruction.operand]); continue;
      case Opcode::kExp: last = Exp(last); continue;
      case Opcode::kLog: last = Log(last); continue;
      case Opcode::kSqrt: last = Sqrt(last); continue;
      case Opcode::kAbs: last = Abs(last); continue;
      case Opcode::kSin: last = Sin(last); continue;
      case Opcode::kCos: last = Cos(last); continue;
      case Opcode::kTan: last = Tan(last); continue;
      case Opcode::kTanh: last = Tanh(last); continue;
      case Opcode::kSinh: last = Sinh(last); continue;
      case Opcode::kCosh: last = Cosh(last); continue;
      case Opcode::kAtan: last = Atan(last); continue;
      default: break;
    }
    T& left = stack[top - 2];
    switch (opcode) {
      case Opcode::kAdd: left = Add(left, last); break;
      case Opcode::kSubtract: left = Subtract(left, last); break;
      case Opcode::kMultiply: left = Multiply(left, last); break;
      case Opcode::kDivide: left = Divide(left, last); break;
      case Opcode::kPow: left = Pow(left, last); break;
      case Opcode::kMin: left = Min(left, last); break;
      case Opcode::kMax: left = Max(left, last); break;
      default: assert(false && "unhandled opcode"); break;
    }
    --top;
  }
  return stack[0];
}

template <typename T>
T CompiledExpression::Evaluate(const VectorX<T>& x, const VectorX<T>& xi) const {
  assert(x.size() >= max_x_index_ && xi.size() >= max_xi_index_);
  if constexpr (std::is_same_v<T, double>) {
    // Enough for any expression within the default depth; deeper ones fall
    // back to the heap.
    constexpr int kInlineStack = 256;
    if (max_stack_ <= kInlineStack) {
      std::array<double, kInlineStack> stack;
      return Run(x, xi, stack.data());
    }
  }
  std::vector<T> stack(static_cast<size_t>(max_stack_));
  T result = Run(x, xi, stack.data());
  if constexpr (!std::is_same_v<T, double>) {
    if (x.size() > 0) {
      PadLike(result, x[0]);
    } else if (xi.size() > 0) {
      PadLike(result, xi[0]);
    }
  }
  return result;
}

// ---------------------------------------------------------------------------
// Jets: the forward second-order pass behind HessianInX and GradientInX.
//
// A jet is [value, gradient (n), lower Hessian packed row by row (n(n+1)/2)]
// in one flat stretch of doubles, and the evaluation stack is an array of
// such stretches, so no operation allocates. A jet flagged constant (a
// literal, or a min/max that picked one) holds only its value: operations
// leave out the derivative terms of a constant operand, exactly as the
// AutoDiff path skips empty derivative vectors, so that an infinite or NaN
// partial (1/b at b = 0, log(a) for a <= 0) only poisons the derivatives
// where AutoDiff's do too. x and xi entries are full jets (xi with zero
// derivatives, like AutoDiffHessianInX's zero-seeded xi), so 0 * NaN stays
// NaN as it does there. The partials below are written as the AutoDiff path
// computes them, so results agree with it up to the order of roundings.
// ---------------------------------------------------------------------------

namespace {

// n either fixed at compile time (kFixedSize > 0) or read at run time.
template <int kFixedSize, bool kHessian>
class JetShape {
 public:
  static constexpr bool kWithHessian = kHessian;

  explicit JetShape(int runtime_size) : runtime_size_(runtime_size) {}
  int size() const {
    if constexpr (kFixedSize > 0) {
      return kFixedSize;
    } else {
      return runtime_size_;
    }
  }
  int packed_size() const { return kWithHessian ? size() * (size() + 1) / 2 : 0; }
  int stride() const { return 1 + size() + packed_size(); }

 private:
  int runtime_size_;
};

// f'(a) and f''(a) of a one-argument function at the operand's value.
struct UnaryPartials {
  double value;
  double first;
  double second;
};

// Partials of f(a, b); `cross` is d2f/da db.
struct BinaryPartials {
  double value;
  double first_in_a;
  double first_in_b;
  double second_in_a;
  double cross;
  double second_in_b;
};

// Seeds x[index] (derivative e_index), or with index -1 an xi entry, whose
// derivatives are explicit zeros rather than absent (see above).
template <typename Shape>
void SetVariable(double* jet, double value, int index, Shape shape) {
  const int n = shape.size();
  jet[0] = value;
  for (int j = 0; j < n; ++j) jet[1 + j] = j == index ? 1.0 : 0.0;
  std::fill_n(jet + 1 + n, shape.packed_size(), 0.0);
}

template <typename Shape>
void CopyJet(double* target, const double* source, bool source_constant, Shape shape) {
  std::copy_n(source, source_constant ? 1 : shape.stride(), target);
}

template <typename Shape>
void NegateJet(double* jet, bool constant, Shape shape) {
  const int count = constant ? 1 : shape.stride();
  for (int i = 0; i < count; ++i) jet[i] = -jet[i];
}

// f(a) in place: H <- f' H + f'' g g', then g <- f' g (the Hessian first,
// while it can still read the old gradient).
template <typename Shape>
void ApplyUnary(double* jet, const UnaryPartials& partials, Shape shape) {
  const int n = shape.size();
  double* gradient = jet + 1;
  if constexpr (Shape::kWithHessian) {
    double* hessian = gradient + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        hessian[entry] = hessian[entry] * partials.first + (gradient[k] * partials.second) * gradient[j];
      }
    }
  }
  for (int j = 0; j < n; ++j) gradient[j] *= partials.first;
  jet[0] = partials.value;
}

// f(a, b) into `a`'s slot by the second-order chain rule, leaving out the
// terms of a constant operand (at most one of the two is constant).
template <typename Shape>
void ApplyBinary(double* a, const double* b, bool a_constant, bool b_constant, const BinaryPartials& partials,
                 Shape shape) {
  const int n = shape.size();
  double* gradient_a = a + 1;
  const double* gradient_b = b + 1;
  if constexpr (Shape::kWithHessian) {
    double* hessian_a = gradient_a + n;
    const double* hessian_b = gradient_b + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        if (b_constant) {
          hessian_a[entry] =
              hessian_a[entry] * partials.first_in_a + (gradient_a[k] * partials.second_in_a) * gradient_a[j];
        } else if (a_constant) {
          hessian_a[entry] =
              hessian_b[entry] * partials.first_in_b + (gradient_b[k] * partials.second_in_b) * gradient_b[j];
        } else {
          hessian_a[entry] = hessian_a[entry] * partials.first_in_a + hessian_b[entry] * partials.first_in_b +
                             (gradient_a[k] * partials.second_in_a) * gradient_a[j] +
                             (gradient_b[k] * partials.second_in_b) * gradient_b[j] +
                             partials.cross * (gradient_a[j] * gradient_b[k] + gradient_b[j] * gradient_a[k]);
        }
      }
    }
  }
  for (int j = 0; j < n; ++j) {
    if (b_constant) {
      gradient_a[j] = gradient_a[j] * partials.first_in_a;
    } else if (a_constant) {
      gradient_a[j] = gradient_b[j] * partials.first_in_b;
    } else {
      gradient_a[j] = gradient_a[j] * partials.first_in_a + gradient_b[j] * partials.first_in_b;
    }
  }
  a[0] = partials.value;
}

// a + b or a - b into `a`'s slot.
template <typename Shape>
void AddJets(double* a, const double* b, bool a_constant, bool b_constant, bool subtract, Shape shape) {
  a[0] = subtract ? a[0] - b[0] : a[0] + b[0];
  if (b_constant) return;
  const int count = shape.stride();
  if (a_constant) {
    for (int i = 1; i < count; ++i) a[i] = subtract ? -b[i] : b[i];
  } else {
    for (int i = 1; i < count; ++i) a[i] = subtract ? a[i] - b[i] : a[i] + b[i];
  }
}

// a * b into `a`'s slot: (a'' b + b' a'^T) + (b'' a + a' b'^T), symmetric.
template <typename Shape>
void MultiplyJets(double* a, const double* b, bool a_constant, bool b_constant, Shape shape) {
  const int n = shape.size();
  const double value_a = a[0], value_b = b[0];
  if (a_constant && b_constant) {
    a[0] = value_a * value_b;
    return;
  }
  if (a_constant || b_constant) {
    // Only the non-constant side has derivatives; it is scaled by the other.
    const double* source = a_constant ? b : a;
    const double factor = a_constant ? value_a : value_b;
    for (int i = 1; i < shape.stride(); ++i) a[i] = source[i] * factor;
    a[0] = value_a * value_b;
    return;
  }
  double* gradient_a = a + 1;
  const double* gradient_b = b + 1;
  if constexpr (Shape::kWithHessian) {
    double* hessian_a = gradient_a + n;
    const double* hessian_b = gradient_b + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        hessian_a[entry] = (hessian_a[entry] * value_b + gradient_b[k] * gradient_a[j]) +
                           (hessian_b[entry] * value_a + gradient_a[k] * gradient_b[j]);
      }
    }
  }
  for (int j = 0; j < n; ++j) gradient_a[j] = gradient_a[j] * value_b + gradient_b[j] * value_a;
  a[0] = value_a * value_b;
}

// Exponents 0 and 1 end the AutoDiff recursion with a slope of a * 0 (not
// an exact zero, so an infinite base still gives NaN there as well).
UnaryPartials PowConstantPartials(double a, double exponent, bool with_second) {
  const double value = PowConstant(a, exponent);
  if (exponent == 0) return {value, a * 0.0, 0.0};
  const double first = PowConstant(a, exponent - 1) * exponent;
  if (!with_second) return {value, first, 0.0};
  const double slope_below = exponent - 1 == 0 ? a * 0.0 : PowConstant(a, exponent - 2) * (exponent - 1);
  return {value, first, slope_below * exponent};
}

// a^b with a non-constant exponent. d/db is log(a) a^b, NaN for a < 0. The
// AutoDiff path differentiates d/da and d/db separately, giving two
// (mathematically equal) mixed partials; its symmetrization averages them.
BinaryPartials PowPartials(double a, double b, bool a_constant, bool b_constant, bool with_second) {
  BinaryPartials partials{};
  partials.value = Pow(a, b);
  const double power_below = Pow(a, AddConstant(b, -1.0));  // a^(b-1)
  const double log_a = b_constant ? 0.0 : Log(a);
  if (!a_constant) partials.first_in_a = Multiply(b, power_below);
  if (!b_constant) partials.first_in_b = log_a * partials.value;
  if (!with_second) return partials;
  if (!a_constant) partials.second_in_a = b * ((b - 1.0) * Pow(a, (b - 1.0) - 1.0));
  if (!b_constant) partials.second_in_b = partials.first_in_b * log_a;
  if (!a_constant && !b_constant) {
    const double from_base = power_below + (log_a * power_below) * b;
    const double from_exponent = (1.0 / a) * partials.value + partials.first_in_a * log_a;
    partials.cross = 0.5 * (from_base + from_exponent);
  }
  return partials;
}

// a / b: the value is an exact quotient, as in Evaluate.
BinaryPartials DividePartials(double a, double b) {
  const double quotient = Divide(a, b);
  const double inverse = Reciprocal(b);
  return {quotient, inverse, -(quotient * inverse), 0.0, -(inverse * inverse), 2.0 * quotient * inverse * inverse};
}

}  // namespace

template <int kFixedSize, bool kWithHessian>
double CompiledExpression::RunJets(const Eigen::VectorXd& x, const Eigen::VectorXd& xi, double* gradient,
                                   double* hessian) const {
  using Shape = JetShape<kFixedSize, kWithHessian>;
  const Shape shape(static_cast<int>(x.size()));
  const int n = shape.size();
  const size_t stride = static_cast<size_t>(shape.stride());
  const size_t depth = static_cast<size_t>(max_stack_);

  // One flat scratch buffer per call; inline (uninitialized) unless the
  // program is deep or n large.
  constexpr size_t kInlineDoubles = 1024;
  constexpr size_t kInlineFlags = 256;
  std::array<double, kInlineDoubles> inline_jets;
  std::array<bool, kInlineFlags> inline_flags;
  std::unique_ptr<double[]> heap_jets;
  std::unique_ptr<bool[]> heap_flags;
  double* jets = inline_jets.data();
  bool* constant = inline_flags.data();
  if (depth * stride > kInlineDoubles) {
    heap_jets = std::make_unique_for_overwrite<double[]>(depth * stride);
    jets = heap_jets.get();
  }
  if (depth > kInlineFlags) {
    heap_flags = std::make_unique_for_overwrite<bool[]>(depth);
    constant = heap_flags.get();
  }

  size_t top = 0;  // number of jets on the stack
  for (const Instruction& instruction : program_) {
    const Opcode opcode = instruction.opcode;
    switch (opcode) {
      case Opcode::kConstant:
        jets[top * stride] = constants_[instruction.operand];
        constant[top++] = true;
        continue;
      case Opcode::kX:
        SetVariable(jets + top * stride, x[instruction.operand], instruction.operand, shape);
        constant[top++] = false;
        continue;
      case Opcode::kXi:
        SetVariable(jets + top * stride, xi[instruction.operand], -1, shape);
        constant[top++] = false;
        continue;
      default:
        break;
    }

    double* last = jets + (top - 1) * stride;
    const bool last_constant = constant[top - 1];
    const double a = last[0];
    UnaryPartials unary{};
    switch (opcode) {
      case Opcode::kNegate:
        NegateJet(last, last_constant, shape);
        continue;
      case Opcode::kAbs:
        if (a < 0) NegateJet(last, last_constant, shape);
        continue;
      case Opcode::kPowConstant:
        unary = PowConstantPartials(a, constants_[instruction.operand], kWithHessian);
        break;
      case Opcode::kExp: {
        const double value = Exp(a);
        unary = {value, value, value};
        break;
      }
      case Opcode::kLog: {
        const double inverse = Reciprocal(a);
        unary = {Log(a), inverse, -(inverse * inverse)};
        break;
      }
      case Opcode::kSqrt: {
        const double root = Sqrt(a);
        const double inverse = Reciprocal(root);
        const double first = inverse * 0.5;
        unary = {root, first, (first * -(inverse * inverse)) * 0.5};
        break;
      }
      case Opcode::kSin: {
        const double value = Sin(a);
        unary = {value, Cos(a), -value};
        break;
      }
      case Opcode::kCos: {
        const double value = Cos(a);
        unary = {value, -Sin(a), -value};
        break;
      }
      case Opcode::kTan: {
        const double value = Tan(a);
        const double first = value * value + 1.0;
        unary = {value, first, 2.0 * value * first};
        break;
      }
      case Opcode::kTanh: {
        const double value = Tanh(a);
        const double first = -(value * value) + 1.0;
        unary = {value, first, -2.0 * value * first};
        break;
      }
      case Opcode::kSinh: {
        const double value = Sinh(a);
        unary = {value, Cosh(a), value};
        break;
      }
      case Opcode::kCosh: {
        const double value = Cosh(a);
        unary = {value, Sinh(a), value};
        break;
      }
      case Opcode::kAtan: {
        const double inverse = Reciprocal(a * a + 1.0);
        unary = {Atan(a), inverse, (2.0 * a) * -(inverse * inverse)};
        break;
      }
      default: {
        // Binary: the left operand's slot receives the result.
        double* left = jets + (top - 2) * stride;
        bool& left_constant = constant[top - 2];
        const double b = last[0];
        const double left_value = left[0];
        --top;
        switch (opcode) {
          case Opcode::kAdd:
          case Opcode::kSubtract:
            AddJets(left, last, left_constant, last_constant, opcode == Opcode::kSubtract, shape);
            break;
          case Opcode::kMultiply:
            MultiplyJets(left, last, left_constant, last_constant, shape);
            break;
          case Opcode::kDivide:
            if (left_constant && last_constant) {
              left[0] = Divide(left_value, b);
            } else {
              ApplyBinary(left, last, left_constant, last_constant, DividePartials(left_value, b), shape);
            }
            break;
          case Opcode::kPow:
            if (left_constant && last_constant) {
              left[0] = Pow(left_value, b);
            } else {
              ApplyBinary(left, last, left_constant, last_constant,
                          PowPartials(left_value, b, left_constant, last_constant, kWithHessian), shape);
            }
            break;
          case Opcode::kMin:
          case Opcode::kMax: {
            // As Min/Max: a NaN operand wins, the first on a tie.
            const bool pick_right = !std::isnan(left_value) &&
                                    (std::isnan(b) || (opcode == Opcode::kMin ? b < left_value : b > left_value));
            if (pick_right) {
              CopyJet(left, last, last_constant, shape);
              left_constant = last_constant;
            }
            break;
          }
          default:
            assert(false && "unhandled opcode");
            break;
        }
        if (opcode != Opcode::kMin && opcode != Opcode::kMax) left_constant = left_constant && last_constant;
        continue;
      }
    }
    if (last_constant) {
      last[0] = unary.value;
    } else {
      ApplyUnary(last, unary, shape);
    }
  }

  // A constant result has no derivatives: they are zero.
  const double* result = jets;
  const bool result_constant = constant[0];
  for (int j = 0; j < n; ++j) gradient[j] = result_constant ? 0.0 : result[1 + j];
  if constexpr (kWithHessian) {
    const double* packed = result + 1 + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        const double value = result_constant ? 0.0 : packed[entry];
        hessian[j + k * n] = value;
        hessian[k + j * n] = value;
      }
    }
  }
  return result[0];
}

template <bool kWithHessian>
double CompiledExpression::DispatchJets(const Eigen::VectorXd& x, const Eigen::VectorXd& xi, double* gradient,
                                        double* hessian) const {
  // Fixed-size jets for the common small n; 0 selects the run-time size.
  switch (x.size()) {
    case 1: return RunJets<1, kWithHessian>(x, xi, gradient, hessian);
    case 2: return RunJets<2, kWithHessian>(x, xi, gradient, hessian);
    case 3: return RunJets<3, kWithHessian>(x, xi, gradient, hessian);
    case 4: return RunJets<4, kWithHessian>(x, xi, gradient, hessian);
    default: return RunJets<0, kWithHessian>(x, xi, gradient, hessian);
  }
}

ConstraintHessianInX CompiledExpression::HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  assert(x.size() >= max_x_index_ && xi.size() >= max_xi_index_);
  ConstraintHessianInX out;
  const Eigen::Index n = x.size();
  out.grad_x.resize(n);
  out.hess_x.resize(n, n);
  double* gradient = out.grad_x.data();
  double* hessian = out.hess_x.data();
  out.value = DispatchJets<true>(x, xi, gradient, hessian);
  return out;
}

ConstraintGradientInX CompiledExpression::GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  assert(x.size() >= max_x_index_ && xi.size() >= max_xi_index_);
  ConstraintGradientInX out;
  const Eigen::Index n = x.size();
  out.grad_x.resize(n);
  double* gradient = out.grad_x.data();
  out.value = DispatchJets<false>(x, xi, gradient, nullptr);
  return out;
}

template double CompiledExpression::Evaluate<double>(const VectorX<double>&, const VectorX<double>&) const;
template AutoDiff CompiledExpression::Evaluate<AutoDiff>(const VectorX<AutoDiff>&,
                                                         const VectorX<AutoDiff>&) const;
template AutoDiff2 CompiledExpression::Evaluate<AutoDiff2>(const VectorX<AutoDiff2>&,
                                                           const VectorX<AutoDiff2>&) const;
template AutoDiff3 CompiledExpression::Evaluate<AutoDiff3>(const VectorX<AutoDiff3>&,
                                                           const VectorX<AutoDiff3>&) const;

}  // namespace drc
