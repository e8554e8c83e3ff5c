// CompiledExpression: Compile hands the text to the compiler
// (expression_compiler.cc), Evaluate runs the program on a stack of any
// scalar (the arithmetic is expression_dual_internal.h), HessianInX /
// GradientInX run the jet pass (expression_jets.cc), and GradientNormInX
// the jet pass with derivatives in xi (expression_gradient_norm_jets.cc).

#include "solvers/constraints/expression.h"

#include <array>
#include <cassert>
#include <type_traits>
#include <vector>

#include "solvers/constraints/expression_compiler_internal.h"
#include "solvers/constraints/expression_dual_internal.h"
#include "solvers/constraints/expression_jets_internal.h"

namespace drc {

using internal::ExpressionInstruction;
using internal::ExpressionOpcode;

StatusOr<CompiledExpression> CompiledExpression::Compile(std::string_view text, int num_x, int num_xi,
                                                         const ExpressionLimits& limits) {
  StatusOr<internal::ExpressionProgram> program = internal::CompileExpressionProgram(text, num_x, num_xi, limits);
  if (!program.ok()) return program.status();
  return CompiledExpression(std::move(program).value());
}

template <typename T>
T CompiledExpression::Run(const VectorX<T>& x, const VectorX<T>& xi, T* stack) const {
  using namespace internal;  // the scalar operations, one overload set for every T
  int top = 0;  // number of values on the stack
  for (const ExpressionInstruction& instruction : program_.instructions) {
    const ExpressionOpcode opcode = instruction.opcode;
    if (opcode == ExpressionOpcode::kConstant) {
      stack[top++] = Constant<T>(program_.constants[instruction.operand]);
      continue;
    }
    if (opcode == ExpressionOpcode::kX || opcode == ExpressionOpcode::kXi) {
      stack[top++] = (opcode == ExpressionOpcode::kX ? x : xi)[instruction.operand];
      continue;
    }
    T& last = stack[top - 1];
    switch (opcode) {
      case ExpressionOpcode::kNegate: last = Negate(last); continue;
      case ExpressionOpcode::kPowConstant: last = PowConstant(last, program_.constants[instruction.operand]); continue;
      case ExpressionOpcode::kExp: last = Exp(last); continue;
      case ExpressionOpcode::kLog: last = Log(last); continue;
      case ExpressionOpcode::kSqrt: last = Sqrt(last); continue;
      case ExpressionOpcode::kAbs: last = Abs(last); continue;
      case ExpressionOpcode::kSin: last = Sin(last); continue;
      case ExpressionOpcode::kCos: last = Cos(last); continue;
      case ExpressionOpcode::kTan: last = Tan(last); continue;
      case ExpressionOpcode::kTanh: last = Tanh(last); continue;
      case ExpressionOpcode::kSinh: last = Sinh(last); continue;
      case ExpressionOpcode::kCosh: last = Cosh(last); continue;
      case ExpressionOpcode::kAtan: last = Atan(last); continue;
      default: break;
    }
    T& left = stack[top - 2];
    switch (opcode) {
      case ExpressionOpcode::kAdd: left = Add(left, last); break;
      case ExpressionOpcode::kSubtract: left = Subtract(left, last); break;
      case ExpressionOpcode::kMultiply: left = Multiply(left, last); break;
      case ExpressionOpcode::kDivide: left = Divide(left, last); break;
      case ExpressionOpcode::kPow: left = Pow(left, last); break;
      case ExpressionOpcode::kMin: left = Min(left, last); break;
      case ExpressionOpcode::kMax: left = Max(left, last); break;
      default: assert(false && "unhandled opcode"); break;
    }
    --top;
  }
  return stack[0];
}

template <typename T>
T CompiledExpression::Evaluate(const VectorX<T>& x, const VectorX<T>& xi) const {
  assert(x.size() >= max_x_index() && xi.size() >= max_xi_index());
  if constexpr (std::is_same_v<T, double>) {
    // Enough for any expression within the default depth; deeper ones fall
    // back to the heap.
    constexpr int kInlineStack = 256;
    if (program_.max_stack <= kInlineStack) {
      std::array<double, kInlineStack> stack;
      return Run(x, xi, stack.data());
    }
  }
  std::vector<T> stack(static_cast<size_t>(program_.max_stack));
  T result = Run(x, xi, stack.data());
  if constexpr (!std::is_same_v<T, double>) {
    if (x.size() > 0) {
      internal::PadLike(result, x[0]);
    } else if (xi.size() > 0) {
      internal::PadLike(result, xi[0]);
    }
  }
  return result;
}

ConstraintHessianInX CompiledExpression::HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  assert(x.size() >= max_x_index() && xi.size() >= max_xi_index());
  ConstraintHessianInX out;
  const Eigen::Index n = x.size();
  out.grad_x.resize(n);
  out.hess_x.resize(n, n);
  double* gradient = out.grad_x.data();
  double* hessian = out.hess_x.data();
  out.value = internal::EvaluateJets<true>(program_, x, xi, gradient, hessian);
  return out;
}

ConstraintGradientInX CompiledExpression::GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  assert(x.size() >= max_x_index() && xi.size() >= max_xi_index());
  ConstraintGradientInX out;
  const Eigen::Index n = x.size();
  out.grad_x.resize(n);
  double* gradient = out.grad_x.data();
  out.value = internal::EvaluateJets<false>(program_, x, xi, gradient, nullptr);
  return out;
}

GradientNormInX CompiledExpression::GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                                    bool with_hessian) const {
  assert(x.size() >= max_x_index() && xi.size() >= max_xi_index());
  const Eigen::Index n = x.size(), m = xi.size();
  drc::GradientNormInX out;
  out.grad_xi = Eigen::VectorXd::Zero(m);
  out.mixed = Eigen::MatrixXd::Zero(m, n);
  out.grad_x = Eigen::VectorXd::Zero(n);
  if (with_hessian) out.hess_x = Eigen::MatrixXd::Zero(n, n);
  if (m == 0) return out;
  if (with_hessian) {
    internal::EvaluateGradientNormJets<true>(program_, x, xi, out);
  } else {
    internal::EvaluateGradientNormJets<false>(program_, x, xi, out);
  }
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
