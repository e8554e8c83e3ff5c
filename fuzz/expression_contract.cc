#include "fuzz/expression_contract.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdint>

#include "solvers/common/autodiff.h"
#include "solvers/constraints/expression.h"

namespace drc::fuzz {
namespace {

// Bit-identical, except that NaN matches NaN and -0 matches +0: the passes
// may order a sum of zeros differently (x * 0 + -0), which changes nothing.
bool Same(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || (a == 0 && b == 0) ||
         std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

std::string Text(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

// One of four points: moderate, zero, negative, large; entries differ so
// that a swapped index shows.
double Coordinate(int point, int index, bool uncertain) {
  const double i = index + 1;
  switch (point) {
    case 0: return uncertain ? -0.3 + 0.2 * i : 0.25 + 0.25 * i;
    case 1: return 0.0;
    case 2: return uncertain ? 2.0 * i : -1.5 * i;
    default: return uncertain ? -1e3 * i : 1e3 * i;
  }
}

}  // namespace

std::string ExpressionInput(int num_x, int num_xi, int point, std::string_view text) {
  std::string input(1, static_cast<char>((num_x & 7) | ((num_xi & 7) << 3) | ((point & 3) << 6)));
  input.append(text);
  return input;
}

Status CheckExpressionContract(std::string_view input) {
  if (input.empty()) return Status();
  const auto control = static_cast<unsigned char>(input[0]);
  const int num_x = control & 7;
  const int num_xi = (control >> 3) & 7;
  const int point = control >> 6;
  const std::string_view text = input.substr(1);

  StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(text, num_x, num_xi);
  if (!compiled.ok()) {
    if (compiled.status().code() != StatusCode::kInvalidArgument) {
      return ContractBroken("Compile failed with " + compiled.status().ToString() + " instead of invalid_argument");
    }
    if (!compiled.status().field().empty()) {
      return ContractBroken(
          "Compile's error names field '" + compiled.status().field() + "'; the caller owns the pointer",
          compiled.status().field());
    }
    return Status();
  }
  const CompiledExpression& expression = *compiled;
  if (expression.max_x_index() > num_x || expression.max_xi_index() > num_xi) {
    return ContractBroken("compiled formula reads x" + std::to_string(expression.max_x_index()) + " / xi" +
                          std::to_string(expression.max_xi_index()) + " with n = " + std::to_string(num_x) +
                          ", m = " + std::to_string(num_xi));
  }
  if (expression.num_nodes() == 0) return ContractBroken("compiled program is empty");

  Eigen::VectorXd x(num_x), xi(num_xi);
  for (int i = 0; i < num_x; ++i) x[i] = Coordinate(point, i, false);
  for (int j = 0; j < num_xi; ++j) xi[j] = Coordinate(point, j, true);

  const double value = expression.Evaluate<double>(x, xi);
  const ConstraintHessianInX hessian = expression.HessianInX(x, xi);
  const ConstraintGradientInX gradient = expression.GradientInX(x, xi);
  if (!Same(hessian.value, value)) {
    return ContractBroken("HessianInX value " + Text(hessian.value) + " differs from Evaluate's " + Text(value));
  }
  if (!Same(gradient.value, value)) {
    return ContractBroken("GradientInX value " + Text(gradient.value) + " differs from Evaluate's " + Text(value));
  }
  if (hessian.grad_x.size() != num_x || gradient.grad_x.size() != num_x || hessian.hess_x.rows() != num_x ||
      hessian.hess_x.cols() != num_x) {
    return ContractBroken("derivatives are not sized n = " + std::to_string(num_x));
  }
  for (int i = 0; i < num_x; ++i) {
    if (!Same(gradient.grad_x[i], hessian.grad_x[i])) {
      return ContractBroken("gradient entry " + std::to_string(i) + ": GradientInX " + Text(gradient.grad_x[i]) +
                            ", HessianInX " + Text(hessian.grad_x[i]));
    }
    for (int j = 0; j < i; ++j) {
      if (!Same(hessian.hess_x(i, j), hessian.hess_x(j, i))) {
        return ContractBroken("Hessian is not symmetric at (" + std::to_string(i) + ", " + std::to_string(j) + ")");
      }
    }
  }

  VectorX<AutoDiff> seeded_x(num_x), constant_xi(num_xi);
  for (int i = 0; i < num_x; ++i) seeded_x[i] = AutoDiff(x[i], num_x, i);
  for (int j = 0; j < num_xi; ++j) constant_xi[j] = AutoDiff(xi[j]);
  const AutoDiff dual = expression.Evaluate<AutoDiff>(seeded_x, constant_xi);
  if (!Same(dual.value(), value)) {
    return ContractBroken("Evaluate<AutoDiff> value " + Text(dual.value()) + " differs from Evaluate<double>'s " +
                          Text(value));
  }
  if (num_x > 0 && dual.derivatives().size() != num_x) {
    return ContractBroken("Evaluate<AutoDiff> left " + std::to_string(dual.derivatives().size()) +
                          " derivatives, not n = " + std::to_string(num_x));
  }
  return Status();
}

}  // namespace drc::fuzz
