// The jet pass behind CompiledExpression::GradientNormInX: r(x) =
// ||grad_xi C(x, xi)|| and its x-derivatives without nested AutoDiff.
//
// Every stack entry is a "number" of 1 + m blocks. Block 0 is C's jet in x
// (value, gradient, and with the Hessian pass the lower Hessian packed row by
// row); block 1 + k is the jet in x of dC/dxi_k. That is the ring of jets in
// x extended by m first-order infinitesimals in xi (e_k e_l = 0), so
//   f(a + sum_k e_k b_k) = f(a) + sum_k e_k f'(a) b_k,
// with f(a) and the slope f'(a) both taken as jets in x (the slope's needs
// f'' and, for its Hessian, f''' at a's value). At the end block 1 + k holds
// g_k = dC/dxi_k, row k of M = dg/dx and d2 g_k / dx2, from which
//   dr/dx = M'u,  d2r/dx2 = (M'M - (M'u)(M'u)') / r + sum_k u_k d2 g_k/dx2,
// u = g / r. As in expression_jets.cc a number flagged constant holds only
// its value and operations leave out its derivative terms, while x and xi
// entries are full numbers with explicit zeros, as AutoDiffGradientNormInX
// seeds them.

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <memory>

#include "solvers/constraints/expression_dual_internal.h"
#include "solvers/constraints/expression_jets_internal.h"
#include "solvers/constraints/expression_partials_internal.h"

namespace drc::internal {
namespace {

// n fixed at compile time (kFixedSize > 0) or read at run time; m always at
// run time.
template <int kFixedSize, bool kHessian>
class NumberShape {
 public:
  static constexpr bool kWithHessian = kHessian;

  NumberShape(int runtime_size, int num_uncertain) : runtime_size_(runtime_size), num_uncertain_(num_uncertain) {}
  int size() const {
    if constexpr (kFixedSize > 0) {
      return kFixedSize;
    } else {
      return runtime_size_;
    }
  }
  int num_uncertain() const { return num_uncertain_; }
  int packed_size() const { return kWithHessian ? size() * (size() + 1) / 2 : 0; }
  /// Doubles per jet in x.
  int jet() const { return 1 + size() + packed_size(); }
  /// Doubles per number: 1 + m jets.
  int stride() const { return (1 + num_uncertain_) * jet(); }

 private:
  int runtime_size_;
  int num_uncertain_;
};

// f and its first three derivatives at the operand's value.
struct UnaryDerivatives {
  double value;
  double first;
  double second;
  double third;
};

// --- Jets in x (value, gradient, packed Hessian). `out` may be an operand.

// out = f(a) by the chain rule from f's value and first two derivatives.
template <typename Shape>
void JetChain(double* out, const double* a, double value, double first, double second, Shape shape) {
  const int n = shape.size();
  const double* gradient = a + 1;
  if constexpr (Shape::kWithHessian) {
    const double* hessian = gradient + n;
    double* hessian_out = out + 1 + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        hessian_out[entry] = hessian[entry] * first + (gradient[k] * second) * gradient[j];
      }
    }
  }
  for (int j = 0; j < n; ++j) out[1 + j] = gradient[j] * first;
  out[0] = value;
}

// out = a * b.
template <typename Shape>
void JetMultiply(double* out, const double* a, const double* b, Shape shape) {
  const int n = shape.size();
  const double value_a = a[0], value_b = b[0];
  const double* gradient_a = a + 1;
  const double* gradient_b = b + 1;
  if constexpr (Shape::kWithHessian) {
    const double* hessian_a = gradient_a + n;
    const double* hessian_b = gradient_b + n;
    double* hessian_out = out + 1 + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        hessian_out[entry] = (hessian_a[entry] * value_b + gradient_b[k] * gradient_a[j]) +
                             (hessian_b[entry] * value_a + gradient_a[k] * gradient_b[j]);
      }
    }
  }
  for (int j = 0; j < n; ++j) out[1 + j] = gradient_a[j] * value_b + gradient_b[j] * value_a;
  out[0] = value_a * value_b;
}

// out = f(a, b) from f's partials at the operands' values (b's value is
// not read, so `b` may stand for b shifted by a constant).
template <typename Shape>
void JetBinaryChain(double* out, const double* a, const double* b, const BinaryPartials& partials, Shape shape) {
  const int n = shape.size();
  const double* gradient_a = a + 1;
  const double* gradient_b = b + 1;
  if constexpr (Shape::kWithHessian) {
    const double* hessian_a = gradient_a + n;
    const double* hessian_b = gradient_b + n;
    double* hessian_out = out + 1 + n;
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int k = 0; k <= j; ++k, ++entry) {
        hessian_out[entry] = hessian_a[entry] * partials.first_in_a + hessian_b[entry] * partials.first_in_b +
                             (gradient_a[k] * partials.second_in_a) * gradient_a[j] +
                             (gradient_b[k] * partials.second_in_b) * gradient_b[j] +
                             partials.cross * (gradient_a[j] * gradient_b[k] + gradient_b[j] * gradient_a[k]);
      }
    }
  }
  for (int j = 0; j < n; ++j) out[1 + j] = gradient_a[j] * partials.first_in_a + gradient_b[j] * partials.first_in_b;
  out[0] = partials.value;
}

// --- Numbers (1 + m jets). `scratch` has room for kScratchJets jets.

constexpr int kScratchJets = 4;

// f(A) in place for a non-constant A.
template <typename Shape>
void NumberUnary(double* number, const UnaryDerivatives& f, double* scratch, Shape shape) {
  const int jet = shape.jet();
  double* slope = scratch;  // f'(a) as a jet in x
  JetChain(slope, number, f.first, f.second, f.third, shape);
  for (int k = 1; k <= shape.num_uncertain(); ++k) JetMultiply(number + k * jet, number + k * jet, slope, shape);
  JetChain(number, number, f.value, f.first, f.second, shape);
}

// The infinitesimal parts of f(A, B) into A's: b_k(A) <- slope_a b_k(A) +
// slope_b b_k(B), the slopes being f's partials as jets in x.
template <typename Shape>
void NumberBinaryDuals(double* a, const double* b, const double* slope_a, const double* slope_b, double* scratch,
                       Shape shape) {
  const int jet = shape.jet();
  for (int k = 1; k <= shape.num_uncertain(); ++k) {
    double* dual_a = a + k * jet;
    JetMultiply(scratch, b + k * jet, slope_b, shape);
    JetMultiply(dual_a, dual_a, slope_a, shape);
    for (int i = 0; i < jet; ++i) dual_a[i] += scratch[i];
  }
}

template <typename Shape>
void NumberMultiply(double* a, const double* b, double* scratch, Shape shape) {
  // The slopes of a * b are b and a: the primal jets, still unchanged.
  NumberBinaryDuals(a, b, b, a, scratch, shape);
  JetMultiply(a, a, b, shape);
}

template <typename Shape>
void NumberDivide(double* a, const double* b, double* scratch, Shape shape) {
  const int jet = shape.jet();
  double* quotient = scratch;
  double* inverse = scratch + jet;        // slope in a: 1 / b
  double* slope_b = scratch + 2 * jet;    // -(a / b) / b
  JetBinaryChain(quotient, a, b, DividePartials(a[0], b[0]), shape);
  const double reciprocal = Reciprocal(b[0]);
  JetChain(inverse, b, reciprocal, -(reciprocal * reciprocal), 2.0 * reciprocal * reciprocal * reciprocal, shape);
  JetMultiply(slope_b, quotient, inverse, shape);
  for (int i = 0; i < jet; ++i) slope_b[i] = -slope_b[i];
  NumberBinaryDuals(a, b, inverse, slope_b, scratch + 3 * jet, shape);
  std::copy_n(quotient, jet, a);
}

// a^b with neither operand constant: slopes b a^(b-1) and log(a) a^b.
template <typename Shape>
void NumberPow(double* a, const double* b, double* scratch, Shape shape) {
  const int jet = shape.jet();
  double* power = scratch;
  double* slope_a = scratch + jet;
  double* slope_b = scratch + 2 * jet;
  const double value_a = a[0], value_b = b[0];
  JetBinaryChain(power, a, b, PowPartials(value_a, value_b, false, false, Shape::kWithHessian), shape);
  // a^(b-1) through b's jet shifted by -1 (JetBinaryChain reads no value of b).
  JetBinaryChain(slope_a, a, b, PowPartials(value_a, value_b - 1.0, false, false, Shape::kWithHessian), shape);
  JetMultiply(slope_a, slope_a, b, shape);
  const double inverse = Reciprocal(value_a);
  JetChain(slope_b, a, Log(value_a), inverse, -(inverse * inverse), shape);
  JetMultiply(slope_b, slope_b, power, shape);
  NumberBinaryDuals(a, b, slope_a, slope_b, scratch + 3 * jet, shape);
  std::copy_n(power, jet, a);
}

// Every part of the number times `factor`, the value set to `value`.
template <typename Shape>
void NumberScale(double* number, double factor, double value, Shape shape) {
  for (int i = 1; i < shape.stride(); ++i) number[i] *= factor;
  number[0] = value;
}

template <typename Shape>
void NumberNegate(double* number, bool constant, Shape shape) {
  const int count = constant ? 1 : shape.stride();
  for (int i = 0; i < count; ++i) number[i] = -number[i];
}

// a^exponent's derivatives as the AutoDiff recursion computes them: each
// level scales a^(exponent - 1) by the exponent, and exponent 0 ends the
// recursion with a slope of a * 0.
UnaryDerivatives PowConstantDerivatives(double a, double exponent) {
  const double value = PowConstant(a, exponent);
  if (exponent == 0) return {value, a * 0.0, 0.0, 0.0};
  const double first = PowConstant(a, exponent - 1) * exponent;
  if (exponent - 1 == 0) return {value, first, (a * 0.0) * exponent, 0.0};
  const double second = (PowConstant(a, exponent - 2) * (exponent - 1)) * exponent;
  if (exponent - 2 == 0) return {value, first, second, ((a * 0.0) * (exponent - 1)) * exponent};
  return {value, first, second, ((PowConstant(a, exponent - 3) * (exponent - 2)) * (exponent - 1)) * exponent};
}

// f(a) and its derivatives for the one-argument functions.
UnaryDerivatives UnaryFunction(ExpressionOpcode opcode, double a, const ExpressionProgram& program, int operand) {
  switch (opcode) {
    case ExpressionOpcode::kPowConstant:
      return PowConstantDerivatives(a, program.constants[operand]);
    case ExpressionOpcode::kExp: {
      const double value = Exp(a);
      return {value, value, value, value};
    }
    case ExpressionOpcode::kLog: {
      const double inverse = Reciprocal(a);
      const double square = inverse * inverse;
      return {Log(a), inverse, -square, 2.0 * square * inverse};
    }
    case ExpressionOpcode::kSqrt: {
      const double root = Sqrt(a);
      const double inverse = Reciprocal(root);
      const double first = inverse * 0.5;
      const double second = (first * -(inverse * inverse)) * 0.5;
      return {root, first, second, second * -(inverse * inverse) * 1.5};
    }
    case ExpressionOpcode::kSin: {
      const double value = Sin(a), slope = Cos(a);
      return {value, slope, -value, -slope};
    }
    case ExpressionOpcode::kCos: {
      const double value = Cos(a), slope = -Sin(a);
      return {value, slope, -value, -slope};
    }
    case ExpressionOpcode::kTan: {
      const double value = Tan(a);
      const double first = value * value + 1.0;
      return {value, first, 2.0 * value * first, 2.0 * first * (first + 2.0 * value * value)};
    }
    case ExpressionOpcode::kTanh: {
      const double value = Tanh(a);
      const double first = -(value * value) + 1.0;
      return {value, first, -2.0 * value * first, 2.0 * first * (2.0 * value * value - first)};
    }
    case ExpressionOpcode::kSinh: {
      const double value = Sinh(a), slope = Cosh(a);
      return {value, slope, value, slope};
    }
    case ExpressionOpcode::kCosh: {
      const double value = Cosh(a), slope = Sinh(a);
      return {value, slope, value, slope};
    }
    case ExpressionOpcode::kAtan: {
      const double inverse = Reciprocal(a * a + 1.0);
      return {Atan(a), inverse, (2.0 * a) * -(inverse * inverse),
              inverse * inverse * (8.0 * a * a * inverse - 2.0)};
    }
    default:
      assert(false && "not a one-argument function");
      return {a, 0.0, 0.0, 0.0};
  }
}

template <int kFixedSize, bool kWithHessian>
double RunGradientNormJets(const ExpressionProgram& program, const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                           GradientNormInX& out) {
  using Shape = NumberShape<kFixedSize, kWithHessian>;
  const int m = static_cast<int>(xi.size());
  const Shape shape(static_cast<int>(x.size()), m);
  const int n = shape.size();
  const int jet = shape.jet();
  const size_t stride = static_cast<size_t>(shape.stride());
  const size_t depth = static_cast<size_t>(program.max_stack);

  // The stack of numbers, then the scratch jets; inline (uninitialized)
  // unless the program is deep or n, m large.
  constexpr size_t kInlineDoubles = 2048;
  constexpr size_t kInlineFlags = 256;
  const size_t needed = depth * stride + static_cast<size_t>(kScratchJets * jet);
  std::array<double, kInlineDoubles> inline_numbers;
  std::array<bool, kInlineFlags> inline_flags;
  std::unique_ptr<double[]> heap_numbers;
  std::unique_ptr<bool[]> heap_flags;
  double* numbers = inline_numbers.data();
  bool* constant = inline_flags.data();
  if (needed > kInlineDoubles) {
    heap_numbers = std::make_unique_for_overwrite<double[]>(needed);
    numbers = heap_numbers.get();
  }
  if (depth > kInlineFlags) {
    heap_flags = std::make_unique_for_overwrite<bool[]>(depth);
    constant = heap_flags.get();
  }
  double* scratch = numbers + depth * stride;

  size_t top = 0;  // numbers on the stack
  for (const ExpressionInstruction& instruction : program.instructions) {
    const ExpressionOpcode opcode = instruction.opcode;
    switch (opcode) {
      case ExpressionOpcode::kConstant:
        numbers[top * stride] = program.constants[instruction.operand];
        constant[top++] = true;
        continue;
      case ExpressionOpcode::kX:
      case ExpressionOpcode::kXi: {
        // x_i: gradient e_i; xi_k: block 1 + k's value 1; all else zero.
        double* number = numbers + top * stride;
        const bool is_x = opcode == ExpressionOpcode::kX;
        std::fill_n(number, stride, 0.0);
        number[0] = (is_x ? x : xi)[instruction.operand];
        if (is_x) {
          number[1 + instruction.operand] = 1.0;
        } else {
          number[(1 + instruction.operand) * jet] = 1.0;
        }
        constant[top++] = false;
        continue;
      }
      default:
        break;
    }

    double* last = numbers + (top - 1) * stride;
    const bool last_constant = constant[top - 1];
    const double a = last[0];
    switch (opcode) {
      case ExpressionOpcode::kNegate:
        NumberNegate(last, last_constant, shape);
        continue;
      case ExpressionOpcode::kAbs:
        if (a < 0) NumberNegate(last, last_constant, shape);
        last[0] = std::abs(last[0]);  // |-0| is +0, as std::abs gives Evaluate<double>
        continue;
      case ExpressionOpcode::kPowConstant:
      case ExpressionOpcode::kExp:
      case ExpressionOpcode::kLog:
      case ExpressionOpcode::kSqrt:
      case ExpressionOpcode::kSin:
      case ExpressionOpcode::kCos:
      case ExpressionOpcode::kTan:
      case ExpressionOpcode::kTanh:
      case ExpressionOpcode::kSinh:
      case ExpressionOpcode::kCosh:
      case ExpressionOpcode::kAtan: {
        const UnaryDerivatives f = UnaryFunction(opcode, a, program, instruction.operand);
        if (last_constant) {
          last[0] = f.value;
        } else {
          NumberUnary(last, f, scratch, shape);
        }
        continue;
      }
      default:
        break;
    }

    // Binary: the left operand's slot receives the result.
    double* left = numbers + (top - 2) * stride;
    bool& left_constant = constant[top - 2];
    const double b = a, left_value = left[0];
    --top;
    if (opcode == ExpressionOpcode::kMin || opcode == ExpressionOpcode::kMax) {
      // As Min/Max: a NaN operand wins, the first on a tie.
      const bool pick_right = !std::isnan(left_value) &&
                              (std::isnan(b) || (opcode == ExpressionOpcode::kMin ? b < left_value : b > left_value));
      if (pick_right) {
        std::copy_n(last, last_constant ? 1 : stride, left);
        left_constant = last_constant;
      }
      continue;
    }
    if (left_constant && last_constant) {
      switch (opcode) {
        case ExpressionOpcode::kAdd: left[0] = left_value + b; break;
        case ExpressionOpcode::kSubtract: left[0] = left_value - b; break;
        case ExpressionOpcode::kMultiply: left[0] = left_value * b; break;
        case ExpressionOpcode::kDivide: left[0] = Divide(left_value, b); break;
        case ExpressionOpcode::kPow: left[0] = Pow(left_value, b); break;
        default: assert(false && "unhandled opcode"); break;
      }
      continue;
    }
    const bool subtract = opcode == ExpressionOpcode::kSubtract;
    switch (opcode) {
      case ExpressionOpcode::kAdd:
      case ExpressionOpcode::kSubtract:
        if (last_constant) {
          left[0] = subtract ? left_value - b : left_value + b;
        } else if (left_constant) {
          for (size_t i = 1; i < stride; ++i) left[i] = subtract ? -last[i] : last[i];
          left[0] = subtract ? left_value - b : left_value + b;
        } else {
          for (size_t i = 0; i < stride; ++i) left[i] = subtract ? left[i] - last[i] : left[i] + last[i];
        }
        break;
      case ExpressionOpcode::kMultiply:
        if (last_constant) {
          NumberScale(left, b, left_value * b, shape);
        } else if (left_constant) {
          std::copy_n(last, stride, left);
          NumberScale(left, left_value, left_value * b, shape);
        } else {
          NumberMultiply(left, last, scratch, shape);
        }
        break;
      case ExpressionOpcode::kDivide:
        if (last_constant) {
          NumberScale(left, Reciprocal(b), Divide(left_value, b), shape);
        } else if (left_constant) {
          // c / b: slopes -q/b, 2q/b^2, -6q/b^3 with q = c / b.
          const double quotient = Divide(left_value, b), inverse = Reciprocal(b);
          const double first = -(quotient * inverse), second = 2.0 * quotient * inverse * inverse;
          std::copy_n(last, stride, left);
          NumberUnary(left, {quotient, first, second, -3.0 * second * inverse}, scratch, shape);
        } else {
          NumberDivide(left, last, scratch, shape);
        }
        break;
      case ExpressionOpcode::kPow:
        if (last_constant) {
          // a^c: the partials PowPartials uses, one order further.
          const double power_below = Pow(left_value, b - 1.0);
          const double below_that = Pow(left_value, (b - 1.0) - 1.0);
          NumberUnary(left,
                      {Pow(left_value, b), Multiply(b, power_below), b * ((b - 1.0) * below_that),
                       b * ((b - 1.0) * ((b - 2.0) * Pow(left_value, (b - 2.0) - 1.0)))},
                      scratch, shape);
        } else if (left_constant) {
          // c^b: every derivative is log(c)^k c^b.
          const double value = Pow(left_value, b), log_base = Log(left_value);
          const double first = log_base * value, second = first * log_base;
          std::copy_n(last, stride, left);
          NumberUnary(left, {value, first, second, second * log_base}, scratch, shape);
        } else {
          NumberPow(left, last, scratch, shape);
        }
        break;
      default:
        assert(false && "unhandled opcode");
        break;
    }
    left_constant = false;
  }

  // Read g, M and the d2 g_k / dx2 off the result (all zero if constant).
  const double* result = numbers;
  const bool result_constant = constant[0];
  for (int k = 0; k < m; ++k) {
    const double* dual = result + (1 + k) * jet;
    out.grad_xi[k] = result_constant ? 0.0 : dual[0];
    for (int j = 0; j < n; ++j) out.mixed(k, j) = result_constant ? 0.0 : dual[1 + j];
  }
  out.norm = out.grad_xi.norm();
  const bool differentiable = out.norm >= 1e-12 && !result_constant;
  for (int j = 0; j < n; ++j) {
    double sum = 0;
    for (int k = 0; k < m; ++k) sum += out.mixed(k, j) * out.grad_xi[k];
    out.grad_x[j] = differentiable ? sum / out.norm : 0.0;
  }
  if constexpr (kWithHessian) {
    for (int j = 0, entry = 0; j < n; ++j) {
      for (int i = 0; i <= j; ++i, ++entry) {
        double value = 0;
        if (differentiable) {
          double projected = 0, third = 0;
          for (int k = 0; k < m; ++k) {
            projected += out.mixed(k, i) * out.mixed(k, j);
            third += out.grad_xi[k] * result[(1 + k) * jet + 1 + n + entry];
          }
          value = (projected - out.grad_x[i] * out.grad_x[j]) / out.norm + third / out.norm;
        }
        out.hess_x(i, j) = value;
        out.hess_x(j, i) = value;
      }
    }
  }
  return result[0];
}

}  // namespace

template <bool kWithHessian>
double EvaluateGradientNormJets(const ExpressionProgram& program, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& xi, GradientNormInX& out) {
  // Fixed-size jets for the common small n; 0 selects the run-time size.
  switch (x.size()) {
    case 1: return RunGradientNormJets<1, kWithHessian>(program, x, xi, out);
    case 2: return RunGradientNormJets<2, kWithHessian>(program, x, xi, out);
    case 3: return RunGradientNormJets<3, kWithHessian>(program, x, xi, out);
    case 4: return RunGradientNormJets<4, kWithHessian>(program, x, xi, out);
    default: return RunGradientNormJets<0, kWithHessian>(program, x, xi, out);
  }
}

template double EvaluateGradientNormJets<true>(const ExpressionProgram&, const Eigen::VectorXd&,
                                               const Eigen::VectorXd&, GradientNormInX&);
template double EvaluateGradientNormJets<false>(const ExpressionProgram&, const Eigen::VectorXd&,
                                                const Eigen::VectorXd&, GradientNormInX&);

}  // namespace drc::internal
