#pragma once

// Eigen's AutoDiff must see <Eigen/Dense> first.
#include <type_traits>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace drc {

/// Column vector of any scalar.
template <typename T>
using VectorX = Eigen::Matrix<T, Eigen::Dynamic, 1>;

/// Forward-mode first derivatives: value plus gradient over the seeded inputs.
using AutoDiff = Eigen::AutoDiffScalar<Eigen::VectorXd>;
/// Nested forward mode: value, gradient and Hessian over the seeded inputs.
using AutoDiff2 = Eigen::AutoDiffScalar<VectorX<AutoDiff>>;
/// Three levels: used for d/dx and d2/dx2 of grad_xi C (the gradient
/// regularizer's exact Hessian needs third derivatives of C).
using AutoDiff3 = Eigen::AutoDiffScalar<VectorX<AutoDiff2>>;

/// The value of any of the scalars above, as a double.
inline double ValueOf(double v) { return v; }
template <typename D>
double ValueOf(const Eigen::AutoDiffScalar<D>& v) {
  return ValueOf(v.value());
}

/// `value` as scalar T with no derivatives. Nested AutoDiff scalars do not
/// mix with plain doubles in Eigen's operators (only one implicit conversion
/// is allowed), so generic code lifts its constants through this.
template <typename T>
T Constant(double value) {
  if constexpr (std::is_same_v<T, double>) {
    return value;
  } else {
    return T(Constant<typename T::Scalar>(value));
  }
}

}  // namespace drc
