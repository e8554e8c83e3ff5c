#include <algorithm>
#include <cmath>
#include <limits>

#include "solvers/qp/cone_algebra_internal.h"

namespace drc::qp_internal {
namespace {

// u0^2 - ||u1||^2 of one cone block.
double Residual(const Eigen::Ref<const Eigen::VectorXd>& u) {
  return (u[0] - u.tail(u.size() - 1).norm()) * (u[0] + u.tail(u.size() - 1).norm());
}

// Largest alpha in [0, cap] with u + alpha d in SOC, for u strictly inside:
// the first positive root of (u0 + a d0)^2 - ||u1 + a d1||^2.
double ConeStep(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& d, double cap) {
  const Eigen::Index k = u.size() - 1;
  const double a = d[0] * d[0] - d.tail(k).squaredNorm();
  const double b = u[0] * d[0] - u.tail(k).dot(d.tail(k));
  const double c = Residual(u);
  double step = std::numeric_limits<double>::infinity();
  const double discriminant = b * b - a * c;
  if (a == 0) {
    if (b < 0) step = -c / (2 * b);
  } else if (discriminant >= 0) {
    // Roots of a x^2 + 2 b x + c, computed without cancellation.
    const double root_term = -(b + std::copysign(std::sqrt(discriminant), b));
    for (double root : {root_term / a, root_term != 0 ? c / root_term : std::numeric_limits<double>::infinity()}) {
      if (root > 0) step = std::min(step, root);
    }
  }
  // The t >= 0 half: u0 + alpha d0 must not turn negative (the other sheet).
  if (d[0] < 0) step = std::min(step, -u[0] / d[0]);
  return std::min(step, cap);
}

}  // namespace

ConeShape::ConeShape(int linear, std::vector<int> sizes) : num_linear(linear), cone_sizes(std::move(sizes)) {
  int start = num_linear;
  for (int size : cone_sizes) {
    cone_starts.push_back(start);
    start += size;
  }
}

int ConeShape::size() const {
  int rows = num_linear;
  for (int size : cone_sizes) rows += size;
  return rows;
}

int ConeShape::degree() const { return num_linear + static_cast<int>(cone_sizes.size()); }

bool NesterovToddScaling::Compute(const Eigen::VectorXd& s, const Eigen::VectorXd& z) {
  const int l = shape_.num_linear;
  lambda_.resize(s.size());
  linear_w.resize(l);
  for (int i = 0; i < l; ++i) {
    if (!(s[i] > 0) || !(z[i] > 0)) return false;
    linear_w[i] = std::sqrt(s[i] / z[i]);
    lambda_[i] = std::sqrt(s[i] * z[i]);
  }
  const size_t cones = shape_.cone_sizes.size();
  eta.resize(cones);
  w.resize(cones);
  for (size_t c = 0; c < cones; ++c) {
    const int start = shape_.cone_starts[c], size = shape_.cone_sizes[c];
    const auto sc = s.segment(start, size);
    const auto zc = z.segment(start, size);
    const double s_residual = Residual(sc), z_residual = Residual(zc);
    if (!(s_residual > 0) || !(z_residual > 0) || !(sc[0] > 0) || !(zc[0] > 0)) return false;
    const Eigen::VectorXd s_bar = sc / std::sqrt(s_residual);
    Eigen::VectorXd z_bar = zc / std::sqrt(z_residual);
    const double gamma = std::sqrt((1 + s_bar.dot(z_bar)) / 2);
    z_bar.tail(size - 1) *= -1;  // J z_bar
    w[c] = (s_bar + z_bar) / (2 * gamma);
    eta[c] = std::pow(s_residual / z_residual, 0.25);
  }
  // The cones' lambda = W z (the linear part's is above).
  for (size_t c = 0; c < cones; ++c) ApplyConeW(c, z, &lambda_);
  return true;
}

void NesterovToddScaling::ApplyConeW(size_t c, const Eigen::VectorXd& v, Eigen::VectorXd* out) const {
  const int start = shape_.cone_starts[c], k = shape_.cone_sizes[c] - 1;
  const Eigen::VectorXd& wc = w[c];
  const double v0 = v[start];
  const auto v1 = v.segment(start + 1, k);
  const double w1v1 = wc.tail(k).dot(v1);
  (*out)[start] = eta[c] * (wc[0] * v0 + w1v1);
  out->segment(start + 1, k) = eta[c] * (v1 + (v0 + w1v1 / (1 + wc[0])) * wc.tail(k));
}

void NesterovToddScaling::ApplyW(const Eigen::VectorXd& v, Eigen::VectorXd* out) const {
  const int l = shape_.num_linear;
  out->resize(v.size());
  out->head(l) = linear_w.cwiseProduct(v.head(l));
  for (size_t c = 0; c < w.size(); ++c) ApplyConeW(c, v, out);
}

void NesterovToddScaling::ApplyWInverse(const Eigen::VectorXd& v, Eigen::VectorXd* out) const {
  const int l = shape_.num_linear;
  out->resize(v.size());
  out->head(l) = v.head(l).cwiseQuotient(linear_w);
  for (size_t c = 0; c < w.size(); ++c) {
    const int start = shape_.cone_starts[c], k = shape_.cone_sizes[c] - 1;
    const Eigen::VectorXd& wc = w[c];
    const double v0 = v[start];
    const auto v1 = v.segment(start + 1, k);
    const double w1v1 = wc.tail(k).dot(v1);
    (*out)[start] = (wc[0] * v0 - w1v1) / eta[c];
    out->segment(start + 1, k) = (v1 + (-v0 + w1v1 / (1 + wc[0])) * wc.tail(k)) / eta[c];
  }
}

void NesterovToddScaling::ApplyWSquared(const Eigen::VectorXd& v, Eigen::VectorXd* out) const {
  const int l = shape_.num_linear;
  out->resize(v.size());
  out->head(l) = linear_w.cwiseAbs2().cwiseProduct(v.head(l));
  if (w.empty()) return;
  cone_work_.resize(v.size());
  for (size_t c = 0; c < w.size(); ++c) {
    ApplyConeW(c, v, &cone_work_);
    ApplyConeW(c, cone_work_, out);
  }
}

double NesterovToddScaling::WSquaredEntry(int block_start, int i, int j, int cone) const {
  if (cone < 0) return linear_w[block_start] * linear_w[block_start];
  // W^2 = eta^2 (2 w w' - J).
  const Eigen::VectorXd& wc = w[static_cast<size_t>(cone)];
  const double e2 = eta[static_cast<size_t>(cone)] * eta[static_cast<size_t>(cone)];
  double value = 2 * wc[i] * wc[j];
  if (i == j) value += i == 0 ? -1 : 1;
  return e2 * value;
}

void JordanProduct(const ConeShape& shape, const Eigen::VectorXd& u, const Eigen::VectorXd& v, Eigen::VectorXd* out) {
  out->resize(u.size());
  const int l = shape.num_linear;
  out->head(l) = u.head(l).cwiseProduct(v.head(l));
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = shape.cone_starts[c], size = shape.cone_sizes[c];
    const auto uc = u.segment(start, size);
    const auto vc = v.segment(start, size);
    (*out)[start] = uc.dot(vc);
    out->segment(start + 1, size - 1) = uc[0] * vc.tail(size - 1) + vc[0] * uc.tail(size - 1);
  }
}

void JordanDivide(const ConeShape& shape, const Eigen::VectorXd& lambda, const Eigen::VectorXd& r,
                  Eigen::VectorXd* out) {
  out->resize(r.size());
  const int l = shape.num_linear;
  out->head(l) = r.head(l).cwiseQuotient(lambda.head(l));
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = shape.cone_starts[c], k = shape.cone_sizes[c] - 1;
    const double l0 = lambda[start], r0 = r[start];
    const auto l1 = lambda.segment(start + 1, k);
    const auto r1 = r.segment(start + 1, k);
    const double x0 = (l0 * r0 - l1.dot(r1)) / Residual(lambda.segment(start, k + 1));
    (*out)[start] = x0;
    out->segment(start + 1, k) = (r1 - x0 * l1) / l0;
  }
}

Eigen::VectorXd ConeIdentity(const ConeShape& shape) {
  Eigen::VectorXd e = Eigen::VectorXd::Zero(shape.size());
  e.head(shape.num_linear).setOnes();
  for (int start : shape.cone_starts) e[start] = 1;
  return e;
}

double MaxStep(const ConeShape& shape, const Eigen::VectorXd& u, const Eigen::VectorXd& d, double cap) {
  double step = cap;
  for (int i = 0; i < shape.num_linear; ++i) {
    if (d[i] < 0) step = std::min(step, -u[i] / d[i]);
  }
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = shape.cone_starts[c], size = shape.cone_sizes[c];
    step = ConeStep(u.segment(start, size), d.segment(start, size), step);
  }
  return std::max(step, 0.0);
}

double DistanceOutside(const ConeShape& shape, const Eigen::VectorXd& u) {
  double distance = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < shape.num_linear; ++i) distance = std::max(distance, -u[i]);
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = shape.cone_starts[c], size = shape.cone_sizes[c];
    distance = std::max(distance, u.segment(start + 1, size - 1).norm() - u[start]);
  }
  return distance;
}

void MoveInside(const ConeShape& shape, double margin, Eigen::VectorXd* u) {
  for (int i = 0; i < shape.num_linear; ++i) (*u)[i] = std::max((*u)[i], margin);
  for (size_t c = 0; c < shape.cone_sizes.size(); ++c) {
    const int start = shape.cone_starts[c], size = shape.cone_sizes[c];
    (*u)[start] = std::max((*u)[start], u->segment(start + 1, size - 1).norm() + margin);
  }
}

double ConeViolation(const ConeShape& shape, const Eigen::VectorXd& u) {
  return std::max(0.0, DistanceOutside(shape, u));
}

}  // namespace drc::qp_internal
