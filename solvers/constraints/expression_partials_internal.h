#pragma once

// Partial derivatives of the two-argument operations at their operands'
// values, shared by the jet passes (expression_jets.cc,
// expression_gradient_norm_jets.cc). Written as the AutoDiff path computes
// them, so that the passes agree with it up to the order of roundings. Not
// part of drc's public API.

#include "solvers/constraints/expression_dual_internal.h"

namespace drc::internal {

/// Value and partials of f(a, b); `cross` is d2f/da db.
struct BinaryPartials {
  double value;
  double first_in_a;
  double first_in_b;
  double second_in_a;
  double cross;
  double second_in_b;
};

/// a^b with a non-constant exponent; a constant operand's partials are left
/// zero and the second partials are computed only `with_second`. d/db is
/// log(a) a^b, NaN for a < 0. The AutoDiff path differentiates d/da and d/db
/// separately, giving two (mathematically equal) mixed partials; its
/// symmetrization averages them.
inline BinaryPartials PowPartials(double a, double b, bool a_constant, bool b_constant, bool with_second) {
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

/// a / b: the value is an exact quotient, as in Evaluate.
inline BinaryPartials DividePartials(double a, double b) {
  const double quotient = Divide(a, b);
  const double inverse = Reciprocal(b);
  return {quotient, inverse, -(quotient * inverse), 0.0, -(inverse * inverse), 2.0 * quotient * inverse * inverse};
}

}  // namespace drc::internal
