#include "solvers/constraints/expression_compiler_internal.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <charconv>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "solvers/constraints/expression_dual_internal.h"
#include "solvers/constraints/expression_lexer_internal.h"

namespace drc::internal {
namespace {

struct FunctionInfo {
  std::string_view name;
  int arity;
  ExpressionOpcode opcode;
};

// Recursive descent emitting postfix code, folding constants as it goes: a
// constant operand is always exactly one trailing kConstant, so folding pops
// the operands' pushes and pushes the result.
class Compiler {
 public:
  Compiler(std::string_view text, int num_x, int num_xi, const ExpressionLimits& limits)
      : text_(text), lexer_(text), num_x_(num_x), num_xi_(num_xi), limits_(limits) {}

  StatusOr<ExpressionProgram> Compile() {
    if (num_x_ < 0 || num_xi_ < 0) {
      return Status::Invalid("", "variable counts must be non-negative (n = " + std::to_string(num_x_) +
                                     ", m = " + std::to_string(num_xi_) + ")");
    }
    if (text_.size() > static_cast<size_t>(std::max(limits_.max_length, 0))) {
      return Status::Invalid("", "expression is longer than " + std::to_string(limits_.max_length) +
                                     " characters");
    }
    if (std::all_of(text_.begin(), text_.end(), IsExpressionSpace)) return Status::Invalid("", "expression is empty");
    DRC_RETURN_IF_ERROR(lexer_.Advance());
    size_t start = 0;
    DRC_RETURN_IF_ERROR(ParseExpression(start));
    if (lexer_.token().kind != ExpressionTokenKind::kEnd) return lexer_.Unexpected();
    return Finish();
  }

 private:
  // Before pooling, instructions carry their constant inline.
  struct Pending {
    ExpressionOpcode opcode;
    int32_t index = 0;
    double constant = 0;
  };

  static const FunctionInfo* FindFunction(std::string_view name) {
    static constexpr std::array<FunctionInfo, 14> kFunctions = {{
        {"exp", 1, ExpressionOpcode::kExp},   {"log", 1, ExpressionOpcode::kLog},
        {"sqrt", 1, ExpressionOpcode::kSqrt}, {"abs", 1, ExpressionOpcode::kAbs},
        {"sin", 1, ExpressionOpcode::kSin},   {"cos", 1, ExpressionOpcode::kCos},
        {"tan", 1, ExpressionOpcode::kTan},   {"tanh", 1, ExpressionOpcode::kTanh},
        {"sinh", 1, ExpressionOpcode::kSinh}, {"cosh", 1, ExpressionOpcode::kCosh},
        {"atan", 1, ExpressionOpcode::kAtan}, {"pow", 2, ExpressionOpcode::kPow},
        {"min", 2, ExpressionOpcode::kMin},   {"max", 2, ExpressionOpcode::kMax},
    }};
    for (const FunctionInfo& f : kFunctions) {
      if (f.name == name) return &f;
    }
    return nullptr;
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
    return end == start + 1 && code_[start].opcode == ExpressionOpcode::kConstant;
  }
  void EmitConstant(double value) { code_.push_back(Pending{ExpressionOpcode::kConstant, 0, value}); }

  static double Fold(ExpressionOpcode opcode, double a, double b) {
    switch (opcode) {
      case ExpressionOpcode::kAdd: return Add(a, b);
      case ExpressionOpcode::kSubtract: return Subtract(a, b);
      case ExpressionOpcode::kMultiply: return Multiply(a, b);
      case ExpressionOpcode::kDivide: return Divide(a, b);
      case ExpressionOpcode::kNegate: return Negate(a);
      case ExpressionOpcode::kPow: return Pow(a, b);
      case ExpressionOpcode::kExp: return Exp(a);
      case ExpressionOpcode::kLog: return Log(a);
      case ExpressionOpcode::kSqrt: return Sqrt(a);
      case ExpressionOpcode::kAbs: return Abs(a);
      case ExpressionOpcode::kSin: return Sin(a);
      case ExpressionOpcode::kCos: return Cos(a);
      case ExpressionOpcode::kTan: return Tan(a);
      case ExpressionOpcode::kTanh: return Tanh(a);
      case ExpressionOpcode::kSinh: return Sinh(a);
      case ExpressionOpcode::kCosh: return Cosh(a);
      case ExpressionOpcode::kAtan: return Atan(a);
      case ExpressionOpcode::kMin: return Min(a, b);
      case ExpressionOpcode::kMax: return Max(a, b);
      default: break;
    }
    assert(false && "not a foldable opcode");
    return 0;
  }

  // Code for the operand starting at `start` is on the end of code_.
  void EmitUnary(ExpressionOpcode opcode, size_t start) {
    if (IsConstantAt(start, code_.size())) {
      code_.back().constant = Fold(opcode, code_.back().constant, 0);
      return;
    }
    code_.push_back(Pending{opcode});
  }

  // The left operand's code starts at `left`, the right one's at `right`.
  void EmitBinary(ExpressionOpcode opcode, size_t left, size_t right) {
    const bool left_constant = IsConstantAt(left, right);
    const bool right_constant = IsConstantAt(right, code_.size());
    if (left_constant && right_constant) {
      const double value = Fold(opcode, code_[left].constant, code_[right].constant);
      code_.resize(left);
      EmitConstant(value);
      return;
    }
    if (opcode == ExpressionOpcode::kPow && right_constant) {
      const double exponent = code_.back().constant;
      code_.back() = Pending{ExpressionOpcode::kPowConstant, 0, exponent};
      return;
    }
    code_.push_back(Pending{opcode});
  }

  // expression := term (('+' | '-') term)*
  Status ParseExpression(size_t& start) {
    start = code_.size();
    size_t ignored = 0;
    DRC_RETURN_IF_ERROR(ParseTerm(ignored));
    while (lexer_.token().kind == ExpressionTokenKind::kPlus || lexer_.token().kind == ExpressionTokenKind::kMinus) {
      const ExpressionOpcode opcode = lexer_.token().kind == ExpressionTokenKind::kPlus ? ExpressionOpcode::kAdd : ExpressionOpcode::kSubtract;
      DRC_RETURN_IF_ERROR(CountNode());
      DRC_RETURN_IF_ERROR(lexer_.Advance());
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
    while (lexer_.token().kind == ExpressionTokenKind::kStar || lexer_.token().kind == ExpressionTokenKind::kSlash) {
      const ExpressionOpcode opcode = lexer_.token().kind == ExpressionTokenKind::kStar ? ExpressionOpcode::kMultiply : ExpressionOpcode::kDivide;
      DRC_RETURN_IF_ERROR(CountNode());
      DRC_RETURN_IF_ERROR(lexer_.Advance());
      size_t right = 0;
      DRC_RETURN_IF_ERROR(ParseUnary(right));
      EmitBinary(opcode, start, right);
    }
    return Status();
  }

  // unary := ('+' | '-') unary | power
  Status ParseUnary(size_t& start) {
    start = code_.size();
    if (lexer_.token().kind != ExpressionTokenKind::kPlus && lexer_.token().kind != ExpressionTokenKind::kMinus) return ParsePower(start);
    const bool negate = lexer_.token().kind == ExpressionTokenKind::kMinus;
    if (negate) DRC_RETURN_IF_ERROR(CountNode());
    DRC_RETURN_IF_ERROR(lexer_.Advance());
    DRC_RETURN_IF_ERROR(Enter());
    size_t operand = 0;
    DRC_RETURN_IF_ERROR(ParseUnary(operand));
    Leave();
    if (negate) EmitUnary(ExpressionOpcode::kNegate, operand);
    return Status();
  }

  // power := primary ('^' unary)?; the exponent being a unary makes '^'
  // right-associative and lets it take a sign (2^-1).
  Status ParsePower(size_t& start) {
    DRC_RETURN_IF_ERROR(ParsePrimary(start));
    if (lexer_.token().kind != ExpressionTokenKind::kCaret) return Status();
    DRC_RETURN_IF_ERROR(CountNode());
    DRC_RETURN_IF_ERROR(lexer_.Advance());
    DRC_RETURN_IF_ERROR(Enter());
    size_t exponent = 0;
    DRC_RETURN_IF_ERROR(ParseUnary(exponent));
    Leave();
    EmitBinary(ExpressionOpcode::kPow, start, exponent);
    return Status();
  }

  // primary := number | 'pi' | variable | function '(' arguments ')' | '(' expression ')'
  Status ParsePrimary(size_t& start) {
    start = code_.size();
    switch (lexer_.token().kind) {
      case ExpressionTokenKind::kNumber:
        DRC_RETURN_IF_ERROR(CountNode());
        EmitConstant(lexer_.token().number);
        return lexer_.Advance();
      case ExpressionTokenKind::kName:
        return ParseName();
      case ExpressionTokenKind::kOpen: {
        DRC_RETURN_IF_ERROR(lexer_.Advance());
        DRC_RETURN_IF_ERROR(Enter());
        size_t inner = 0;
        DRC_RETURN_IF_ERROR(ParseExpression(inner));
        Leave();
        if (lexer_.token().kind != ExpressionTokenKind::kClose) return lexer_.Error(lexer_.token().begin, "expected ')' but found " + lexer_.Found());
        return lexer_.Advance();
      }
      default:
        return lexer_.Unexpected();
    }
  }

  Status ParseName() {
    const ExpressionToken name_token = lexer_.token();
    const std::string_view name = lexer_.TokenText(name_token);
    if (name == "pi") {
      DRC_RETURN_IF_ERROR(CountNode());
      EmitConstant(std::numbers::pi);
      return lexer_.Advance();
    }
    if (const FunctionInfo* function = FindFunction(name)) return ParseCall(*function, name_token);
    const bool is_xi = name.size() > 2 && name.substr(0, 2) == "xi";
    const bool is_x = !is_xi && name.size() > 1 && name[0] == 'x';
    const std::string_view digits = name.substr(is_xi ? 2 : 1);
    const bool numbered = (is_x || is_xi) && std::all_of(digits.begin(), digits.end(), IsDecimalDigit) &&
                          (digits.size() == 1 || digits[0] != '0');
    if (!numbered) return lexer_.Error(name_token.begin, "unknown name " + QuoteToken(name));
    const int count = is_xi ? num_xi_ : num_x_;
    int index = 0;
    if (digits.size() <= 9) (void)std::from_chars(digits.data(), digits.data() + digits.size(), index);
    if (digits.size() > 9 || index < 1 || index > count) {
      return lexer_.Error(name_token.begin, "index " + std::string(digits) + " of " + (is_xi ? "xi" : "x") +
                                         " is out of range (" + (is_xi ? "m" : "n") + " = " +
                                         std::to_string(count) + ")");
    }
    DRC_RETURN_IF_ERROR(CountNode());
    code_.push_back(Pending{is_xi ? ExpressionOpcode::kXi : ExpressionOpcode::kX, index - 1, 0});
    int& largest = is_xi ? max_xi_index_ : max_x_index_;
    largest = std::max(largest, index);
    return lexer_.Advance();
  }

  Status ParseCall(const FunctionInfo& function, const ExpressionToken& name_token) {
    DRC_RETURN_IF_ERROR(lexer_.Advance());
    if (lexer_.token().kind != ExpressionTokenKind::kOpen) {
      return lexer_.Error(lexer_.token().begin, "expected '(' after " + QuoteToken(function.name) + " but found " + lexer_.Found());
    }
    DRC_RETURN_IF_ERROR(lexer_.Advance());
    DRC_RETURN_IF_ERROR(Enter());
    std::vector<size_t> arguments;
    if (lexer_.token().kind != ExpressionTokenKind::kClose) {
      while (true) {
        size_t argument = 0;
        DRC_RETURN_IF_ERROR(ParseExpression(argument));
        arguments.push_back(argument);
        if (lexer_.token().kind == ExpressionTokenKind::kClose) break;
        if (lexer_.token().kind != ExpressionTokenKind::kComma) {
          return lexer_.Error(lexer_.token().begin, "expected ',' or ')' but found " + lexer_.Found());
        }
        DRC_RETURN_IF_ERROR(lexer_.Advance());
      }
    }
    Leave();
    if (static_cast<int>(arguments.size()) != function.arity) {
      return lexer_.Error(name_token.begin, "function " + QuoteToken(function.name) + " takes " +
                                         std::to_string(function.arity) +
                                         (function.arity == 1 ? " argument" : " arguments") + ", got " +
                                         std::to_string(arguments.size()));
    }
    DRC_RETURN_IF_ERROR(CountNode());
    const ExpressionOpcode opcode = function.opcode;
    if (function.arity == 1) {
      EmitUnary(opcode, arguments[0]);
    } else {
      EmitBinary(opcode, arguments[0], arguments[1]);
    }
    return lexer_.Advance();
  }

  // Pools the constants (bitwise, so -0.0 stays distinct from 0.0) and sizes
  // the evaluation stack.
  ExpressionProgram Finish() {
    ExpressionProgram out;
    out.max_x_index = max_x_index_;
    out.max_xi_index = max_xi_index_;
    out.instructions.reserve(code_.size());
    int depth = 0;
    for (const Pending& pending : code_) {
      int32_t operand = pending.index;
      if (pending.opcode == ExpressionOpcode::kConstant || pending.opcode == ExpressionOpcode::kPowConstant) {
        const auto same = [&](double c) {
          return std::bit_cast<uint64_t>(c) == std::bit_cast<uint64_t>(pending.constant);
        };
        auto found = std::find_if(out.constants.begin(), out.constants.end(), same);
        if (found == out.constants.end()) {
          out.constants.push_back(pending.constant);
          found = out.constants.end() - 1;
        }
        operand = static_cast<int32_t>(found - out.constants.begin());
      }
      out.instructions.push_back(ExpressionInstruction{pending.opcode, operand});
      switch (pending.opcode) {
        case ExpressionOpcode::kConstant:
        case ExpressionOpcode::kX:
        case ExpressionOpcode::kXi: ++depth; break;
        case ExpressionOpcode::kAdd:
        case ExpressionOpcode::kSubtract:
        case ExpressionOpcode::kMultiply:
        case ExpressionOpcode::kDivide:
        case ExpressionOpcode::kPow:
        case ExpressionOpcode::kMin:
        case ExpressionOpcode::kMax: --depth; break;
        default: break;
      }
      out.max_stack = std::max(out.max_stack, depth);
    }
    assert(depth == 1);
    return out;
  }

  std::string_view text_;
  ExpressionLexer lexer_;
  int num_x_;
  int num_xi_;
  ExpressionLimits limits_;
  std::vector<Pending> code_;
  int nodes_ = 0;
  int depth_ = 0;
  int max_x_index_ = 0;
  int max_xi_index_ = 0;
};

}  // namespace

StatusOr<ExpressionProgram> CompileExpressionProgram(std::string_view text, int num_x, int num_xi,
                                                     const ExpressionLimits& limits) {
  return Compiler(text, num_x, num_xi, limits).Compile();
}

}  // namespace drc::internal
