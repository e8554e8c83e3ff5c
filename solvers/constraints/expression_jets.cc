#include "solvers/constraints/expression_jets_internal.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <memory>

#include "solvers/constraints/expression_dual_internal.h"
#include "solvers/constraints/expression_partials_internal.h"

namespace drc::internal {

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

template <int kFixedSize, bool kWithHessian>
double RunJets(const ExpressionProgram& program, const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
               double* gradient, double* hessian) {
  using Shape = JetShape<kFixedSize, kWithHessian>;
  const Shape shape(static_cast<int>(x.size()));
  const int n = shape.size();
  const size_t stride = static_cast<size_t>(shape.stride());
  const size_t depth = static_cast<size_t>(program.max_stack);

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
  for (const ExpressionInstruction& instruction : program.instructions) {
    const ExpressionOpcode opcode = instruction.opcode;
    switch (opcode) {
      case ExpressionOpcode::kConstant:
        jets[top * stride] = program.constants[instruction.operand];
        constant[top++] = true;
        continue;
      case ExpressionOpcode::kX:
        SetVariable(jets + top * stride, x[instruction.operand], instruction.operand, shape);
        constant[top++] = false;
        continue;
      case ExpressionOpcode::kXi:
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
      case ExpressionOpcode::kNegate:
        NegateJet(last, last_constant, shape);
        continue;
      case ExpressionOpcode::kAbs:
        if (a < 0) NegateJet(last, last_constant, shape);
        last[0] = std::abs(last[0]);  // |-0| is +0, as std::abs gives Evaluate<double>
        continue;
      case ExpressionOpcode::kPowConstant:
        unary = PowConstantPartials(a, program.constants[instruction.operand], kWithHessian);
        break;
      case ExpressionOpcode::kExp: {
        const double value = Exp(a);
        unary = {value, value, value};
        break;
      }
      case ExpressionOpcode::kLog: {
        const double inverse = Reciprocal(a);
        unary = {Log(a), inverse, -(inverse * inverse)};
        break;
      }
      case ExpressionOpcode::kSqrt: {
        const double root = Sqrt(a);
        const double inverse = Reciprocal(root);
        const double first = inverse * 0.5;
        unary = {root, first, (first * -(inverse * inverse)) * 0.5};
        break;
      }
      case ExpressionOpcode::kSin: {
        const double value = Sin(a);
        unary = {value, Cos(a), -value};
        break;
      }
      case ExpressionOpcode::kCos: {
        const double value = Cos(a);
        unary = {value, -Sin(a), -value};
        break;
      }
      case ExpressionOpcode::kTan: {
        const double value = Tan(a);
        const double first = value * value + 1.0;
        unary = {value, first, 2.0 * value * first};
        break;
      }
      case ExpressionOpcode::kTanh: {
        const double value = Tanh(a);
        const double first = -(value * value) + 1.0;
        unary = {value, first, -2.0 * value * first};
        break;
      }
      case ExpressionOpcode::kSinh: {
        const double value = Sinh(a);
        unary = {value, Cosh(a), value};
        break;
      }
      case ExpressionOpcode::kCosh: {
        const double value = Cosh(a);
        unary = {value, Sinh(a), value};
        break;
      }
      case ExpressionOpcode::kAtan: {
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
          case ExpressionOpcode::kAdd:
          case ExpressionOpcode::kSubtract:
            AddJets(left, last, left_constant, last_constant, opcode == ExpressionOpcode::kSubtract, shape);
            break;
          case ExpressionOpcode::kMultiply:
            MultiplyJets(left, last, left_constant, last_constant, shape);
            break;
          case ExpressionOpcode::kDivide:
            if (left_constant && last_constant) {
              left[0] = Divide(left_value, b);
            } else {
              ApplyBinary(left, last, left_constant, last_constant, DividePartials(left_value, b), shape);
            }
            break;
          case ExpressionOpcode::kPow:
            if (left_constant && last_constant) {
              left[0] = Pow(left_value, b);
            } else {
              ApplyBinary(left, last, left_constant, last_constant,
                          PowPartials(left_value, b, left_constant, last_constant, kWithHessian), shape);
            }
            break;
          case ExpressionOpcode::kMin:
          case ExpressionOpcode::kMax: {
            // As Min/Max: a NaN operand wins, the first on a tie.
            const bool pick_right = !std::isnan(left_value) &&
                                    (std::isnan(b) || (opcode == ExpressionOpcode::kMin ? b < left_value : b > left_value));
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
        if (opcode != ExpressionOpcode::kMin && opcode != ExpressionOpcode::kMax) left_constant = left_constant && last_constant;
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


}  // namespace

template <bool kWithHessian>
double EvaluateJets(const ExpressionProgram& program, const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                    double* gradient, double* hessian) {
  // Fixed-size jets for the common small n; 0 selects the run-time size.
  switch (x.size()) {
    case 1: return RunJets<1, kWithHessian>(program, x, xi, gradient, hessian);
    case 2: return RunJets<2, kWithHessian>(program, x, xi, gradient, hessian);
    case 3: return RunJets<3, kWithHessian>(program, x, xi, gradient, hessian);
    case 4: return RunJets<4, kWithHessian>(program, x, xi, gradient, hessian);
    default: return RunJets<0, kWithHessian>(program, x, xi, gradient, hessian);
  }
}


template double EvaluateJets<true>(const ExpressionProgram&, const Eigen::VectorXd&, const Eigen::VectorXd&,
                                   double*, double*);
template double EvaluateJets<false>(const ExpressionProgram&, const Eigen::VectorXd&, const Eigen::VectorXd&,
                                    double*, double*);

}  // namespace drc::internal
