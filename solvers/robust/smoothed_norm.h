#pragma once

#include <cmath>

#include <Eigen/Dense>

namespace drc {

/// The kernel method bounds ||h||_H by tau through sqrt(b'b + delta^2) <= tau
/// with delta = kNormSmoothing: unlike b'b <= tau^2 it is convex and smooth at
/// b = 0 (where Ipopt otherwise meets a vanishing constraint gradient), and it
/// only overstates the norm, by at most delta, so certificates stay valid.
inline constexpr double kNormSmoothing = 1e-8;

/// sqrt(b'b + delta^2).
inline double SmoothedNorm(const Eigen::VectorXd& b) {
  return std::sqrt(b.squaredNorm() + kNormSmoothing * kNormSmoothing);
}

/// Its gradient b / s (s = SmoothedNorm(b)).
inline Eigen::VectorXd SmoothedNormGradient(const Eigen::VectorXd& b) { return b / SmoothedNorm(b); }

/// Its Hessian (I - b b' / s^2) / s.
inline Eigen::MatrixXd SmoothedNormHessian(const Eigen::VectorXd& b) {
  const double s = SmoothedNorm(b);
  return (Eigen::MatrixXd::Identity(b.size(), b.size()) - b * b.transpose() / (s * s)) / s;
}

}  // namespace drc
