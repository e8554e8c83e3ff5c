#pragma once

// The expression compiler's contract on any text (solvers/constraints/
// expression.h): Compile never crashes and fails only with invalid-argument
// and an empty field; a compiled formula reads no index beyond n and m, and
// its three evaluators agree: Evaluate<double>, Evaluate<AutoDiff>,
// HessianInX and GradientInX give bit-identical values (NaN matching NaN),
// the last two identical gradients, the Hessian is symmetric and every
// derivative has the promised size.

#include <string>
#include <string_view>

#include "fuzz/contract_status.h"

namespace drc::fuzz {

/// Fuzz input: byte 0 holds n (bits 0-2), m (bits 3-5) and which of four
/// evaluation points to use (bits 6-7); the rest is the formula's text.
Status CheckExpressionContract(std::string_view input);

/// The input that compiles `text` for n = `num_x`, m = `num_xi` (each 0..7)
/// at evaluation point `point` (0..3).
std::string ExpressionInput(int num_x, int num_xi, int point, std::string_view text);

}  // namespace drc::fuzz
