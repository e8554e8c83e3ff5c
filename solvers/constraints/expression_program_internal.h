#pragma once

// The compiled form of an expression: a flat postfix program over a value
// stack. Shared by the compiler that emits it, CompiledExpression's stack
// machine and the jet pass; not part of drc's public API (use
// CompiledExpression, solvers/constraints/expression.h).

#include <cstdint>
#include <vector>

namespace drc::internal {

/// One postfix operation. Leaves push one value; unary operations replace
/// the top of the stack; binary ones pop the right operand and replace the
/// left one.
enum class ExpressionOpcode : uint8_t {
  kConstant,     ///< push constants[operand]
  kX,            ///< push x[operand] (0-based)
  kXi,           ///< push xi[operand] (0-based)
  kAdd,
  kSubtract,
  kMultiply,
  kDivide,
  kNegate,
  kPow,          ///< a^b, both from the stack
  kPowConstant,  ///< a^constants[operand]
  kExp,
  kLog,
  kSqrt,
  kAbs,
  kSin,
  kCos,
  kTan,
  kTanh,
  kSinh,
  kCosh,
  kAtan,
  kMin,
  kMax,
};

/// An opcode and its operand: an index into ExpressionProgram::constants
/// for kConstant and kPowConstant, a 0-based variable index for kX and kXi,
/// unused (0) otherwise.
struct ExpressionInstruction {
  ExpressionOpcode opcode;
  int32_t operand;
};

/// A constant-folded postfix program and what running it needs.
struct ExpressionProgram {
  /// The instructions in evaluation order; running them leaves one value.
  std::vector<ExpressionInstruction> instructions;
  /// The pooled constants (bitwise distinct, so -0.0 and 0.0 are two).
  std::vector<double> constants;
  /// Most values on the stack at any point of the run.
  int max_stack = 0;
  /// Largest 1-based x index read; 0 when none.
  int max_x_index = 0;
  /// Largest 1-based xi index read; 0 when none.
  int max_xi_index = 0;
};

}  // namespace drc::internal
