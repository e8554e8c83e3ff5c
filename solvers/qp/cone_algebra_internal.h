#pragma once

// The algebra of the cone K = R+^l x SOC(d_1) x ... that the interior-point
// method needs: Nesterov-Todd scaling W (with W z = W^-1 s = lambda),
// Jordan products and their inverse, the identity e, and the longest step
// that stays inside K. Vectors hold the whole cone, linear part first.

#include <vector>

#include <Eigen/Dense>

namespace drc::qp_internal {

/// The shape of K: l linear rows, then cones of the given sizes.
struct ConeShape {
  int num_linear = 0;
  std::vector<int> cone_sizes;
  std::vector<int> cone_starts;  ///< first row of each cone

  ConeShape() = default;
  ConeShape(int linear, std::vector<int> sizes);
  int size() const;    ///< rows of K
  int degree() const;  ///< l + number of cones (the barrier's parameter)
};

/// Nesterov-Todd scaling at a strictly feasible (s, z): W symmetric, block
/// diagonal; for the linear part W = diag(sqrt(s / z)), for each cone
/// W = eta * [w0 w1'; w1 I + w1 w1'/(1 + w0)] with w'Jw = 1.
class NesterovToddScaling {
 public:
  explicit NesterovToddScaling(const ConeShape& shape) : shape_(shape) {}

  /// Computes W and lambda; false when s or z is not strictly inside K.
  bool Compute(const Eigen::VectorXd& s, const Eigen::VectorXd& z);

  void ApplyW(const Eigen::VectorXd& v, Eigen::VectorXd* out) const;
  void ApplyWInverse(const Eigen::VectorXd& v, Eigen::VectorXd* out) const;
  /// W^2 v.
  void ApplyWSquared(const Eigen::VectorXd& v, Eigen::VectorXd* out) const;
  /// Entry (i, j) of W^2 for i, j in one block (the linear part: i == j).
  double WSquaredEntry(int block_start, int i, int j, int cone) const;
  const Eigen::VectorXd& lambda() const { return lambda_; }

  // Per-linear-row w_i, per cone (eta, w).
  Eigen::VectorXd linear_w;
  std::vector<double> eta;
  std::vector<Eigen::VectorXd> w;

 private:
  /// W v on cone c's block of v, into the same block of out.
  void ApplyConeW(size_t c, const Eigen::VectorXd& v, Eigen::VectorXd* out) const;

  const ConeShape& shape_;
  Eigen::VectorXd lambda_;
  mutable Eigen::VectorXd cone_work_;  // ApplyWSquared's W v
};

/// u o v (Jordan product), blockwise.
/// `out` (resized; not u or v) = u o v.
void JordanProduct(const ConeShape& shape, const Eigen::VectorXd& u, const Eigen::VectorXd& v, Eigen::VectorXd* out);
/// x with lambda o x = r (lambda strictly inside K).
/// (`out` resized; not lambda or r.)
void JordanDivide(const ConeShape& shape, const Eigen::VectorXd& lambda, const Eigen::VectorXd& r,
                  Eigen::VectorXd* out);
/// The identity e of K (1 on linear rows, (1, 0, ..) per cone).
Eigen::VectorXd ConeIdentity(const ConeShape& shape);
/// The largest alpha (capped at `cap`) with u + alpha d in K, for u inside K.
double MaxStep(const ConeShape& shape, const Eigen::VectorXd& u, const Eigen::VectorXd& d, double cap);
/// inf { alpha : u + alpha e in K } (negative when u is strictly inside).
double DistanceOutside(const ConeShape& shape, const Eigen::VectorXd& u);
/// Moves each block of u into K's interior by at least `margin`: a linear
/// entry to max(u_i, margin), a cone's u0 to at least ||u1|| + margin.
void MoveInside(const ConeShape& shape, double margin, Eigen::VectorXd* u);
/// max over blocks of how far u lies outside K (0 when inside).
double ConeViolation(const ConeShape& shape, const Eigen::VectorXd& u);

}  // namespace drc::qp_internal
