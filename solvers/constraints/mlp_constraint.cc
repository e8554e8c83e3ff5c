#include "solvers/constraints/mlp_constraint.h"

#include <string>

namespace drc {

StatusOr<MlpActivation> ParseMlpActivation(std::string_view name) {
  if (name == "identity") return MlpActivation::kIdentity;
  if (name == "tanh") return MlpActivation::kTanh;
  if (name == "relu") return MlpActivation::kRelu;
  if (name == "softplus") return MlpActivation::kSoftplus;
  if (name == "sigmoid") return MlpActivation::kSigmoid;
  return Status::Invalid("", "unknown activation \"" + std::string(name) +
                                 "\"; expected identity, tanh, relu, softplus or sigmoid");
}

const char* MlpActivationName(MlpActivation activation) {
  switch (activation) {
    case MlpActivation::kIdentity: return "identity";
    case MlpActivation::kTanh: return "tanh";
    case MlpActivation::kRelu: return "relu";
    case MlpActivation::kSoftplus: return "softplus";
    case MlpActivation::kSigmoid: return "sigmoid";
  }
  return "unknown";
}

MlpConstraint::MlpConstraint(std::vector<MlpLayer> layers)
    : UncertainConstraintImpl(static_cast<int>(layers.front().weights.cols()),
                              static_cast<int>(layers.front().weights.cols())),
      layers_(std::move(layers)) {}

StatusOr<std::unique_ptr<MlpConstraint>> MlpConstraint::Create(std::vector<MlpLayer> layers) {
  if (layers.empty()) return Status::Invalid("/layers", "must have at least one layer");
  for (size_t i = 0; i < layers.size(); ++i) {
    const MlpLayer& layer = layers[i];
    const std::string prefix = "/layers/" + std::to_string(i);
    const std::string weights_field = prefix + "/weights";
    if (layer.weights.rows() == 0 || layer.weights.cols() == 0) {
      return Status::Invalid(weights_field, "must have at least one row and one column");
    }
    if (i > 0 && layer.weights.cols() != layers[i - 1].weights.rows()) {
      return Status::Invalid(weights_field, "has " + std::to_string(layer.weights.cols()) +
                                                " columns but the previous layer outputs " +
                                                std::to_string(layers[i - 1].weights.rows()));
    }
    if (i + 1 == layers.size() && layer.weights.rows() != 1) {
      return Status::Invalid(weights_field, "has " + std::to_string(layer.weights.rows()) +
                                                " rows but the last layer must output 1 value");
    }
    for (Eigen::Index row = 0; row < layer.weights.rows(); ++row) {
      for (Eigen::Index column = 0; column < layer.weights.cols(); ++column) {
        if (!std::isfinite(layer.weights(row, column))) {
          return Status::Invalid(weights_field + "/" + std::to_string(row) + "/" + std::to_string(column),
                                 "must be finite");
        }
      }
    }
    if (layer.bias.size() != layer.weights.rows()) {
      return Status::Invalid(prefix + "/bias", "has " + std::to_string(layer.bias.size()) +
                                                   " entries but the weights have " +
                                                   std::to_string(layer.weights.rows()) + " rows");
    }
    for (Eigen::Index row = 0; row < layer.bias.size(); ++row) {
      if (!std::isfinite(layer.bias[row])) {
        return Status::Invalid(prefix + "/bias/" + std::to_string(row), "must be finite");
      }
    }
    switch (layer.activation) {
      case MlpActivation::kIdentity:
      case MlpActivation::kTanh:
      case MlpActivation::kRelu:
      case MlpActivation::kSoftplus:
      case MlpActivation::kSigmoid:
        break;
      default:
        return Status::Invalid(prefix + "/activation", "is not a known activation");
    }
  }
  return std::unique_ptr<MlpConstraint>(new MlpConstraint(std::move(layers)));
}

}  // namespace drc
