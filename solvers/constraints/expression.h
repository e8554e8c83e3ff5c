#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>

#include "solvers/common/autodiff.h"
#include "common/status.h"
#include "solvers/constraints/derivative_results.h"
#include "solvers/constraints/expression_program_internal.h"

namespace drc {

/// Bounds on what Compile accepts, so that a hostile or mistaken request
/// cannot make the daemon recurse deeply or build a huge program.
struct ExpressionLimits {
  /// Longest accepted text, in bytes.
  int max_length = 4096;
  /// Deepest accepted nesting; each parenthesis, function call, unary sign
  /// and exponent adds one level (a plain `x1 + x2` is at level 0).
  int max_depth = 64;
  /// Most accepted syntax nodes before constant folding: one per number,
  /// name, operator, unary minus and function call.
  int max_nodes = 2048;
};

/// A scalar formula over decision variables x1..xn and uncertainties
/// xi1..xim, parsed and constant-folded once into a flat postfix program so
/// that evaluation (on double or any drc::AutoDiff scalar) never re-parses.
///
/// Grammar: `+ - * / ^` (`^` is right-associative and binds tighter than a
/// unary sign, so `-x1^2` is -(x1^2) and `2^-1` is 0.5), unary `-` and `+`,
/// parentheses, C floating literals, the constant `pi`, and the functions
/// exp log sqrt abs sin cos tan tanh sinh cosh atan (one argument) and
/// pow min max (two). `a^c` with a constant exponent c uses pow(a, c), so an
/// integer c works for negative a; with a non-constant exponent the
/// derivative in the exponent is log(a) a^b, which is NaN for a <= 0 (and
/// stays NaN even when that exponent's seeds are zero, as 0 * NaN is NaN).
/// min/max pass on the derivatives of the selected argument (the first on a
/// tie); abs takes the derivative +1 at 0.
///
/// Immutable once compiled; concurrent Evaluate calls on one object are safe.
class CompiledExpression {
 public:
  /// Parses `text` for `num_x` decision variables and `num_xi` uncertainties
  /// (either may be 0). Fails with an invalid-argument status whose field is
  /// empty (the caller prefixes the JSON pointer) and whose message names
  /// the 1-based byte position and the offending token, e.g.
  /// "position 7: unexpected token ')'". Unknown names and out-of-range
  /// indices (including x0) are errors, as is a literal beyond double range.
  static StatusOr<CompiledExpression> Compile(std::string_view text, int num_x, int num_xi,
                                              const ExpressionLimits& limits = {});

  /// The formula's value at (x, xi); derivatives propagate as seeded. `x`
  /// needs at least max_x_index() entries and `xi` at least max_xi_index().
  /// Instantiated for double, AutoDiff, AutoDiff2 and AutoDiff3 only. On
  /// double it does not allocate unless the program needs a deep stack.
  /// A derivative vector left empty by the caller counts as zero; one the
  /// formula leaves empty (it ignores its inputs, or min/max picked a
  /// constant) is filled with zeros shaped like x[0] (else xi[0]), so the
  /// result can be indexed as seeded.
  template <typename T>
  T Evaluate(const VectorX<T>& x, const VectorX<T>& xi) const;

  /// Value, gradient and Hessian in x at (x, xi) with xi held fixed, the
  /// derivatives taken over all x.size() entries. Exists because the NLP asks
  /// for this per scenario row, and nested AutoDiff allocates per operation:
  /// this runs one forward second-order pass with no allocation (for stacks
  /// up to the inline capacity) besides the result. It follows Evaluate's
  /// conventions (abs, min/max, pow, and constants contributing no
  /// derivative terms at all), so it matches AutoDiffHessianInX up to
  /// rounding, and the value exactly. Same size requirements as Evaluate.
  ConstraintHessianInX HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const;
  /// Value and gradient in x at (x, xi), xi fixed: the first-order half of
  /// HessianInX, for the NLP's Jacobian evaluations.
  ConstraintGradientInX GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const;
  /// r(x) = ||grad_xi C(x, xi)|| with grad_xi C (m = xi.size()), its
  /// x-Jacobian (m x n), dr/dx and with `with_hessian` d2r/dx2 (n x n, else
  /// left empty), xi fixed, derivatives over all n = x.size() entries of x;
  /// below r = 1e-12 grad_x and hess_x are zero (see
  /// UncertainConstraint::GradientNormInX). One forward pass over jets in x
  /// that carry first derivatives in xi (third derivatives of C for the
  /// Hessian), with no allocation besides the result for stacks up to the
  /// inline capacity; it follows Evaluate's conventions like HessianInX, so
  /// it matches AutoDiffGradientNormInX up to rounding. Same size
  /// requirements as Evaluate.
  drc::GradientNormInX GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi, bool with_hessian) const;

  /// Largest 1-based x index the formula reads; 0 when it reads none.
  int max_x_index() const { return program_.max_x_index; }
  /// Largest 1-based xi index the formula reads; 0 when it reads none.
  int max_xi_index() const { return program_.max_xi_index; }
  /// Length of the compiled program after constant folding (a measure of
  /// evaluation cost, not of the text: `x1 * (2 + 3)` has 3).
  size_t num_nodes() const { return program_.instructions.size(); }

 private:
  explicit CompiledExpression(internal::ExpressionProgram program) : program_(std::move(program)) {}

  // Runs the program on `stack`, which has room for program_.max_stack values.
  template <typename T>
  T Run(const VectorX<T>& x, const VectorX<T>& xi, T* stack) const;

  internal::ExpressionProgram program_;
};

extern template double CompiledExpression::Evaluate<double>(const VectorX<double>&,
                                                            const VectorX<double>&) const;
extern template AutoDiff CompiledExpression::Evaluate<AutoDiff>(const VectorX<AutoDiff>&,
                                                                const VectorX<AutoDiff>&) const;
extern template AutoDiff2 CompiledExpression::Evaluate<AutoDiff2>(const VectorX<AutoDiff2>&,
                                                                  const VectorX<AutoDiff2>&) const;
extern template AutoDiff3 CompiledExpression::Evaluate<AutoDiff3>(const VectorX<AutoDiff3>&,
                                                                  const VectorX<AutoDiff3>&) const;

}  // namespace drc
