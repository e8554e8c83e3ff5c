#pragma once

// Scalar arithmetic on double and on nested AutoDiff (dual numbers), one
// overload set that CompiledExpression's stack machine runs on every scalar
// and its compiler folds constants with. Not part of drc's public API.
//
// Eigen's own AutoDiffScalar operators are not used: for nested scalars abs,
// atan and pow do not compile, and the binary operators rely on
// make_coherent, which resizes empty derivative vectors through const
// references and silently does nothing when both sides are unevaluated
// expressions, so mixing a constant (empty derivatives) with a seeded value
// several levels deep can produce size mismatches. Here every level is
// written out with the chain rule and an empty derivative vector means zero.

#include <algorithm>
#include <cmath>

#include "solvers/common/autodiff.h"

namespace drc::internal {

/// A forward-mode dual number whose value and derivatives are of scalar S
/// (double, or a Dual itself for higher orders).
template <typename S>
using Dual = Eigen::AutoDiffScalar<VectorX<S>>;

/// The operations on double: plain arithmetic and <cmath>, named so that
/// generic code calls one overload set on every scalar.
inline double Add(double a, double b) { return a + b; }
inline double Subtract(double a, double b) { return a - b; }
inline double Multiply(double a, double b) { return a * b; }
inline double Divide(double a, double b) { return a / b; }
inline double Negate(double a) { return -a; }
inline double Scale(double a, double factor) { return a * factor; }
inline double AddConstant(double a, double constant) { return a + constant; }
inline double Reciprocal(double a) { return 1.0 / a; }
inline double Exp(double a) { return std::exp(a); }
inline double Log(double a) { return std::log(a); }
inline double Sqrt(double a) { return std::sqrt(a); }
inline double Abs(double a) { return std::abs(a); }
inline double Sin(double a) { return std::sin(a); }
inline double Cos(double a) { return std::cos(a); }
inline double Tan(double a) { return std::tan(a); }
inline double Tanh(double a) { return std::tanh(a); }
inline double Sinh(double a) { return std::sinh(a); }
inline double Cosh(double a) { return std::cosh(a); }
inline double Atan(double a) { return std::atan(a); }
inline double Pow(double a, double b) { return std::pow(a, b); }
inline double PowConstant(double a, double exponent) { return std::pow(a, exponent); }

/// The same operations on dual numbers, by the chain rule at every level;
/// the value always comes from the double operation at the innermost level.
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

// The innermost value's zero made +0 (the derivatives untouched).
inline void ClearZeroSign(double* value) {
  if (*value == 0) *value = 0.0;
}
template <typename S>
void ClearZeroSign(Dual<S>* value) {
  ClearZeroSign(&value->value());
}

template <typename S>
Dual<S> Abs(const Dual<S>& a) {
  Dual<S> result = ValueOf(a) < 0 ? Negate(a) : a;
  ClearZeroSign(&result);  // |-0| is +0, as std::abs gives Evaluate<double>
  return result;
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

/// A zero with the derivative structure of `shape` at every level.
inline double ZeroLike(double) { return 0; }
template <typename S>
Dual<S> ZeroLike(const Dual<S>& shape) {
  VectorX<S> derivatives(shape.derivatives().size());
  for (Eigen::Index j = 0; j < derivatives.size(); ++j) derivatives[j] = ZeroLike(shape.derivatives()[j]);
  return Make(ZeroLike(shape.value()), derivatives);
}

/// Fills derivative vectors that are empty in `value` (constant parts) with
/// zeros shaped like `shape`, so that callers may index the result's
/// derivatives as they seeded them even when the formula ignores its inputs
/// (`3`, or a min/max that picks a constant).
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

/// min and max on any scalar; the first argument wins a tie, and the NaN
/// checks make them propagate NaN instead of hiding it.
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

}  // namespace drc::internal
