#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <string_view>
#include <type_traits>
#include <vector>

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

/// The elementwise nonlinearity of one dense layer.
enum class MlpActivation {
  kIdentity,  ///< z
  kTanh,      ///< tanh(z)
  kRelu,      ///< max(z, 0); derivative 1 for z > 0 and 0 for z <= 0
  kSoftplus,  ///< log(1 + exp(z)), evaluated without overflow
  kSigmoid,   ///< 1 / (1 + exp(-z)), evaluated without overflow
};

/// The activation named "identity", "tanh", "relu", "softplus" or "sigmoid"
/// (exact, lower case). Fails with kInvalidArgument and an empty field for
/// any other name; the caller prefixes the field of the name it parsed.
StatusOr<MlpActivation> ParseMlpActivation(std::string_view name);

/// Stable lower-case name of `activation`, the inverse of ParseMlpActivation.
const char* MlpActivationName(MlpActivation activation);

/// One dense layer: out = activation(weights * in + bias).
struct MlpLayer {
  Eigen::MatrixXd weights;  ///< outputs x inputs.
  Eigen::VectorXd bias;     ///< length outputs.
  MlpActivation activation = MlpActivation::kIdentity;
};

namespace mlp_internal {

// Each nonlinearity is written once per scalar level by the chain rule,
// f(z).derivatives() = z.derivatives() * f'(z.value()), with f' itself
// evaluated on the next scalar level down. Compared with composing Eigen's
// exp/log/tanh this keeps every level free of overflow (Eigen's tanh
// differentiates 1/cosh^2, which is inf/inf = NaN at the second level for
// |z| > 710), and the value at every level is exactly the double formula.

template <typename T>
T Sigmoid(const T& z) {
  if constexpr (std::is_same_v<T, double>) {
    // Only ever exponentiate a non-positive number.
    if (z >= 0) return 1.0 / (1.0 + std::exp(-z));
    const double exponential = std::exp(z);
    return exponential / (1.0 + exponential);
  } else {
    using Inner = typename T::Scalar;
    const Inner value = Sigmoid(z.value());
    const Inner slope = value * (Constant<Inner>(1) - value);
    return T(value, z.derivatives() * slope);
  }
}

template <typename T>
T Softplus(const T& z) {
  if constexpr (std::is_same_v<T, double>) {
    return std::log1p(std::exp(-std::abs(z))) + std::max(z, 0.0);
  } else {
    using Inner = typename T::Scalar;
    const Inner slope = Sigmoid(z.value());
    return T(Softplus(z.value()), z.derivatives() * slope);
  }
}

template <typename T>
T Tanh(const T& z) {
  if constexpr (std::is_same_v<T, double>) {
    return std::tanh(z);
  } else {
    using Inner = typename T::Scalar;
    const Inner value = Tanh(z.value());
    const Inner slope = Constant<Inner>(1) - value * value;
    return T(value, z.derivatives() * slope);
  }
}

template <typename T>
T Relu(const T& z) {
  if constexpr (std::is_same_v<T, double>) {
    return z > 0 ? z : 0.0;
  } else {
    using Inner = typename T::Scalar;
    // Scaling (rather than returning a bare constant) keeps the derivative
    // vectors at full size, which nested AutoDiff needs to stay coherent.
    const Inner slope = Constant<Inner>(ValueOf(z) > 0 ? 1.0 : 0.0);
    return T(Relu(z.value()), z.derivatives() * slope);
  }
}

}  // namespace mlp_internal

/// `activation`(z) on double or drc::AutoDiff{,2,3}, with exact derivatives
/// at every level (relu's derivative at exactly 0 is taken as 0).
template <typename T>
T ApplyMlpActivation(MlpActivation activation, const T& z) {
  switch (activation) {
    case MlpActivation::kIdentity: return z;
    case MlpActivation::kTanh: return mlp_internal::Tanh(z);
    case MlpActivation::kRelu: return mlp_internal::Relu(z);
    case MlpActivation::kSoftplus: return mlp_internal::Softplus(z);
    case MlpActivation::kSigmoid: return mlp_internal::Sigmoid(z);
  }
  return z;
}

/// A feed-forward network with scalar output, evaluated at s = x + xi:
/// C(x, xi) = layer_L(... layer_1(s)). The uncertainty adds to the decision,
/// so n == m == the number of columns of the first layer. Immutable; safe
/// to share across threads.
class MlpConstraint final : public UncertainConstraintImpl<MlpConstraint> {
 public:
  /// Takes the layers in evaluation order. Fails with kInvalidArgument at
  /// "/layers" (none), "/layers/i/weights" (no rows or columns, columns not
  /// matching the previous layer's outputs, or a last layer with more than
  /// one row), "/layers/i/weights/r/c" (non-finite), "/layers/i/bias"
  /// (length differs from the rows), "/layers/i/bias/r" (non-finite) or
  /// "/layers/i/activation" (not an MlpActivation value).
  static StatusOr<std::unique_ptr<MlpConstraint>> Create(std::vector<MlpLayer> layers);

  /// Always ConstraintKind::kMlp.
  ConstraintKind kind() const override { return ConstraintKind::kMlp; }

  /// The layers in evaluation order; the last has exactly one row.
  const std::vector<MlpLayer>& layers() const { return layers_; }

  /// C(x, xi); `x` and `xi` must both have the input dimension.
  template <typename T>
  T DoEvalGeneric(const VectorX<T>& x, const VectorX<T>& xi) const {
    VectorX<T> activations(x.size());
    for (Eigen::Index k = 0; k < x.size(); ++k) activations[k] = x[k] + xi[k];
    for (const MlpLayer& layer : layers_) {
      VectorX<T> next(layer.weights.rows());
      for (Eigen::Index row = 0; row < layer.weights.rows(); ++row) {
        T sum = Constant<T>(layer.bias[row]);
        for (Eigen::Index column = 0; column < layer.weights.cols(); ++column) {
          sum += Constant<T>(layer.weights(row, column)) * activations[column];
        }
        next[row] = ApplyMlpActivation(layer.activation, sum);
      }
      activations = std::move(next);
    }
    return activations[0];
  }

 private:
  explicit MlpConstraint(std::vector<MlpLayer> layers);

  std::vector<MlpLayer> layers_;
};

}  // namespace drc
