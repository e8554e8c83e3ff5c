#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/robust/robust_method.h"

namespace drc {

/// The data of Kernel DRC that depends on the scenarios alone, computed
/// once: h(z) = f0 + sum_l alpha_l k(xi_l, z) expands over the scenarios
/// and must majorize C(x, .) at the support points (scenarios + grid).
struct KernelBasis {
  Eigen::MatrixXd scenarios;       ///< N x m expansion points xi_l
  Eigen::MatrixXd support_points;  ///< S x m, the scenarios first
  double bandwidth = 0;            ///< Gaussian sigma
  double epsilon = 0;              ///< MMD radius
  Eigen::MatrixXd gram;            ///< N x N, k(xi_j, xi_l)
  Eigen::MatrixXd support_gram;    ///< S x N, k(z_s, xi_l)
  /// The programs work in beta = L' alpha with L L' = gram + jitter I (a
  /// Cholesky factor): ||h||_H <= ||beta|| then, the norm's Hessian is the
  /// identity instead of an ill-conditioned Gram matrix, and
  /// h(z_s) = f0 + (support_gram L^-T beta)_s exactly.
  Eigen::MatrixXd factor;            ///< N x N lower triangular L
  Eigen::MatrixXd support_features;  ///< S x N, support_gram L^-T
  double jitter = 0;                 ///< added to the diagonal for the factor

  /// The first N support points are the scenarios: h(xi_j) = f0 + row j . beta.
  auto scenario_features() const { return support_features.topRows(scenarios.rows()); }
  /// alpha = L^-T beta.
  Eigen::VectorXd AlphaFromBeta(const Eigen::VectorXd& beta) const;

  /// Builds the basis; the bandwidth is `method.bandwidth` or the median
  /// heuristic of the scenarios (which fails on fewer than two distinct
  /// scenarios: field "/method/bandwidth").
  static StatusOr<KernelBasis> Create(const Eigen::MatrixXd& scenarios, const RobustMethod& method);
};

/// A checkable Kernel DRC certificate: h = f0 + sum_l alpha_l k(xi_l, .)
/// with h(z) >= C(x, z) at every support point and
/// max_j h(xi_j) + epsilon * ||h||_H <= 0 when the constraint holds.
struct KernelCertificate {
  double f0 = 0;
  Eigen::VectorXd alpha;           ///< over the scenarios, in their order
  double bandwidth = 0;
  double epsilon = 0;
  Eigen::MatrixXd scenarios;       ///< N x m expansion points
  Eigen::MatrixXd support_points;  ///< S x m
  double rkhs_norm = 0;            ///< sqrt(alpha' K alpha) as the solver reported it
};

/// What an independent re-check of a certificate found.
struct CertificateCheck {
  bool majorizes = false;        ///< h(z) >= C(x, z) - tolerance at every support point
  double max_shortfall = 0;      ///< max_z (C(x, z) - h(z)), <= tolerance when majorizes
  double rkhs_norm = 0;          ///< sqrt(alpha' K alpha), recomputed
  double certified_value = 0;    ///< max_j h(xi_j) + epsilon * rkhs_norm
  bool certifies_satisfied = false;  ///< majorizes and certified_value <= tolerance
};

/// Re-checks `certificate` for constraint values `constraint_at_support`
/// (C(x, z_s) for each support point, computed by the caller) from its
/// numbers alone, without the solver that produced it. Fails when the
/// certificate's sizes are inconsistent.
StatusOr<CertificateCheck> VerifyKernelCertificate(const KernelCertificate& certificate,
                                                   const Eigen::VectorXd& constraint_at_support,
                                                   double tolerance = 1e-6);

/// The optimal majorant for given constraint values at the support points.
struct KernelMajorantSolution {
  SolveStatus status = SolveStatus::kNumericalError;
  double value = 0;  ///< max_j h(xi_j) + epsilon * ||h||_H at the optimum
  double f0 = 0;
  Eigen::VectorXd alpha;                ///< length N
  double rkhs_norm = 0;
  Eigen::VectorXd support_multipliers;  ///< d value / d C(x, z_s), length S, >= 0
  int iterations = 0;
};

/// Solves min over (f0, alpha) of max_j h(xi_j) + epsilon sqrt(alpha' K alpha)
/// subject to h(z_s) >= c_s, as the conic program in (f0, beta, t, tau):
/// min t + epsilon tau, h(xi_j) <= t, h(z_s) >= c_s, ||beta|| <= tau
/// (smoothed for Ipopt, see smoothed_norm.h; an exact cone for the SQP).
/// `constraint_at_support` has length S. Runs `backend` under its default
/// choice (the SQP, Ipopt when the SQP does not end optimal). When that
/// does not end optimal either (nor a last Ipopt try with the adaptive
/// barrier), `status` says how it ended and the solution is the constant
/// majorant h = max_s c_s (alpha = 0, value = max_s c_s): feasible, hence a
/// valid and conservative upper bound, never the solver's partial iterate.
/// `max_iterations` bounds each try (the default is Ipopt's own limit).
Status SolveKernelMajorant(const KernelBasis& basis, const Eigen::VectorXd& constraint_at_support,
                           NlpBackend* backend, KernelMajorantSolution* solution, int max_iterations = 3000);

}  // namespace drc
