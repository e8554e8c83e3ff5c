#pragma once

// The recursive-descent compiler from expression text to a constant-folded
// postfix program. Not part of drc's public API: CompiledExpression::Compile
// (solvers/constraints/expression.h) is the entry point, and documents the
// grammar.

#include <string_view>

#include "common/status.h"
#include "solvers/constraints/expression.h"
#include "solvers/constraints/expression_program_internal.h"

namespace drc::internal {

/// Parses `text` for `num_x` decision variables and `num_xi` uncertainties
/// into a program whose constant subexpressions are folded (evaluated on
/// double once) and whose constants are pooled. A power with a constant
/// exponent becomes one kPowConstant. Fails as CompiledExpression::Compile
/// documents: invalid argument, empty field, "position N: ..." for errors at
/// a place in the text, and the plain limit and count messages otherwise.
StatusOr<ExpressionProgram> CompileExpressionProgram(std::string_view text, int num_x, int num_xi,
                                                     const ExpressionLimits& limits);

}  // namespace drc::internal
