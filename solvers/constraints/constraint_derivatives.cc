#include "solvers/constraints/constraint_derivatives.h"

#include <cmath>

namespace drc {
namespace {

// Seeding gives every scalar a full-size derivative vector (zeros for
// constants): Eigen's make_coherent is unreliable for nested empty vectors.

AutoDiff Variable1(double value, int size, int index) {
  return AutoDiff(value, Eigen::VectorXd::Unit(size, index));
}
AutoDiff Constant1(double value, int size) { return AutoDiff(value, Eigen::VectorXd::Zero(size)); }

AutoDiff2 Constant2(double value, int outer, int inner) {
  return AutoDiff2(Constant1(value, inner), VectorX<AutoDiff>::Constant(outer, Constant1(0, inner)));
}

// A second-order variable: seeded at both levels over the same `size` inputs.
AutoDiff2 Variable2(double value, int size, int index) {
  VectorX<AutoDiff> outer(size);
  for (int j = 0; j < size; ++j) outer[j] = Constant1(j == index ? 1.0 : 0.0, size);
  return AutoDiff2(Variable1(value, size, index), outer);
}

AutoDiff2 Norm(const VectorX<AutoDiff2>& v) {
  AutoDiff2 sum = v[0] * v[0];
  for (int k = 1; k < v.size(); ++k) sum += v[k] * v[k];
  return sqrt(sum);
}

}  // namespace

ConstraintGradients EvalGradients(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                  const Eigen::VectorXd& xi) {
  const int n = static_cast<int>(x.size()), m = static_cast<int>(xi.size()), size = n + m;
  VectorX<AutoDiff> xa(n), xia(m);
  for (int i = 0; i < n; ++i) xa[i] = Variable1(x[i], size, i);
  for (int k = 0; k < m; ++k) xia[k] = Variable1(xi[k], size, n + k);
  const AutoDiff c = constraint.Eval(xa, xia);
  ConstraintGradients out;
  out.value = c.value();
  Eigen::VectorXd d = c.derivatives().size() == size ? c.derivatives() : Eigen::VectorXd::Zero(size);
  out.grad_x = d.head(n);
  out.grad_xi = d.tail(m);
  return out;
}

ConstraintGradientInX AutoDiffGradientInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                          const Eigen::VectorXd& xi) {
  const int n = static_cast<int>(x.size()), m = static_cast<int>(xi.size());
  VectorX<AutoDiff> xa(n), xia(m);
  for (int i = 0; i < n; ++i) xa[i] = Variable1(x[i], n, i);
  for (int k = 0; k < m; ++k) xia[k] = Constant1(xi[k], n);
  const AutoDiff c = constraint.Eval(xa, xia);
  ConstraintGradientInX out;
  out.value = c.value();
  out.grad_x = c.derivatives().size() == n ? c.derivatives() : Eigen::VectorXd::Zero(n);
  return out;
}

ConstraintHessianInX AutoDiffHessianInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& xi) {
  const int n = static_cast<int>(x.size()), m = static_cast<int>(xi.size());
  VectorX<AutoDiff2> xa(n), xia(m);
  for (int i = 0; i < n; ++i) xa[i] = Variable2(x[i], n, i);
  for (int k = 0; k < m; ++k) xia[k] = Constant2(xi[k], n, n);
  const AutoDiff2 c = constraint.Eval(xa, xia);
  ConstraintHessianInX out;
  out.value = c.value().value();
  out.grad_x = Eigen::VectorXd::Zero(n);
  out.hess_x = Eigen::MatrixXd::Zero(n, n);
  if (c.value().derivatives().size() == n) out.grad_x = c.value().derivatives();
  if (c.derivatives().size() == n) {
    for (int j = 0; j < n; ++j) {
      if (c.derivatives()[j].derivatives().size() == n) out.hess_x.row(j) = c.derivatives()[j].derivatives();
    }
  }
  out.hess_x = 0.5 * (out.hess_x + out.hess_x.transpose()).eval();
  return out;
}

GradientNormInX AutoDiffGradientNormInX(const UncertainConstraint& constraint, const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& xi, bool with_hessian) {
  const int n = static_cast<int>(x.size()), m = static_cast<int>(xi.size());
  GradientNormInX out;
  out.grad_xi = Eigen::VectorXd::Zero(m);
  out.mixed = Eigen::MatrixXd::Zero(m, n);
  out.grad_x = Eigen::VectorXd::Zero(n);
  if (m == 0) {
    if (with_hessian) out.hess_x = Eigen::MatrixXd::Zero(n, n);
    return out;
  }
  // Outer derivatives over xi (m), inner levels over x (n).
  VectorX<AutoDiff2> grad(m);  // grad_xi C as second-order functions of x
  if (with_hessian) {
    VectorX<AutoDiff3> xa(n), xia(m);
    const AutoDiff2 zero2 = Constant2(0, n, n);
    for (int i = 0; i < n; ++i) {
      xa[i] = AutoDiff3(Variable2(x[i], n, i), VectorX<AutoDiff2>::Constant(m, zero2));
    }
    for (int k = 0; k < m; ++k) {
      VectorX<AutoDiff2> seed = VectorX<AutoDiff2>::Constant(m, zero2);
      seed[k] = Constant2(1, n, n);
      xia[k] = AutoDiff3(Constant2(xi[k], n, n), seed);
    }
    const AutoDiff3 c = constraint.Eval(xa, xia);
    for (int k = 0; k < m; ++k) grad[k] = c.derivatives().size() == m ? c.derivatives()[k] : zero2;
  } else {
    // Two levels suffice: inner over x, outer over xi.
    using Mixed = Eigen::AutoDiffScalar<VectorX<AutoDiff>>;
    VectorX<AutoDiff2> xa(n), xia(m);
    const AutoDiff zero1 = Constant1(0, n);
    for (int i = 0; i < n; ++i) xa[i] = Mixed(Variable1(x[i], n, i), VectorX<AutoDiff>::Constant(m, zero1));
    for (int k = 0; k < m; ++k) {
      VectorX<AutoDiff> seed = VectorX<AutoDiff>::Constant(m, zero1);
      seed[k] = Constant1(1, n);
      xia[k] = Mixed(Constant1(xi[k], n), seed);
    }
    const AutoDiff2 c = constraint.Eval(xa, xia);
    for (int k = 0; k < m; ++k) {
      const AutoDiff g = c.derivatives().size() == m ? c.derivatives()[k] : zero1;
      grad[k] = AutoDiff2(g, VectorX<AutoDiff>::Constant(n, zero1));
    }
  }
  for (int k = 0; k < m; ++k) {
    out.grad_xi[k] = grad[k].value().value();
    if (grad[k].value().derivatives().size() == n) out.mixed.row(k) = grad[k].value().derivatives();
  }
  out.norm = out.grad_xi.norm();
  if (with_hessian) out.hess_x = Eigen::MatrixXd::Zero(n, n);
  if (out.norm < 1e-12) return out;
  out.grad_x = out.mixed.transpose() * out.grad_xi / out.norm;
  if (with_hessian) {
    const AutoDiff2 r = Norm(grad);
    if (r.derivatives().size() == n) {
      for (int j = 0; j < n; ++j) {
        if (r.derivatives()[j].derivatives().size() == n) out.hess_x.row(j) = r.derivatives()[j].derivatives();
      }
    }
    out.hess_x = 0.5 * (out.hess_x + out.hess_x.transpose()).eval();
  }
  return out;
}

ConstraintHessianInX UncertainConstraint::HessianInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  return AutoDiffHessianInX(*this, x, xi);
}

ConstraintGradientInX UncertainConstraint::GradientInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi) const {
  return AutoDiffGradientInX(*this, x, xi);
}

GradientNormInX UncertainConstraint::GradientNormInX(const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                                                     bool with_hessian) const {
  return AutoDiffGradientNormInX(*this, x, xi, with_hessian);
}

}  // namespace drc
