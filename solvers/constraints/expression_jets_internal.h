#pragma once

// The forward second-order pass behind CompiledExpression::HessianInX and
// GradientInX: value, gradient and Hessian in x propagated together through
// the compiled program as flat "jets", with no allocation per operation;
// and the pass behind GradientNormInX, whose jets also carry derivatives in
// xi. Not part of drc's public API.

#include <Eigen/Dense>

#include "solvers/constraints/derivative_results.h"
#include "solvers/constraints/expression_program_internal.h"

namespace drc::internal {

/// Runs `program` at (x, xi) with xi held fixed, differentiating in all
/// x.size() entries, and returns the value. Writes x.size() entries of
/// `gradient` and, with kWithHessian, the full symmetric x.size() by
/// x.size() Hessian, column-major, into `hessian` (which may be null
/// otherwise). `x` needs at least program.max_x_index entries and `xi` at
/// least program.max_xi_index. A constant result has zero derivatives.
/// Fixed-size code serves n = 1..4; larger n runs the run-time-sized loop,
/// and a program deeper than the inline buffer uses the heap.
template <bool kWithHessian>
double EvaluateJets(const ExpressionProgram& program, const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                    double* gradient, double* hessian);

extern template double EvaluateJets<true>(const ExpressionProgram&, const Eigen::VectorXd&,
                                          const Eigen::VectorXd&, double*, double*);
extern template double EvaluateJets<false>(const ExpressionProgram&, const Eigen::VectorXd&,
                                           const Eigen::VectorXd&, double*, double*);

/// The pass behind CompiledExpression::GradientNormInX: runs `program` at
/// (x, xi) on jets in x (of order 2 with kWithHessian, else 1) that also
/// carry the first derivative in each xi entry (itself such a jet in x), so
/// the result holds grad_xi C, d/dx grad_xi C and, at order 2, the third
/// derivatives d3C/dxi dx dx. Fills `out` as
/// UncertainConstraint::GradientNormInX documents; `out` must come sized
/// (grad_xi m = xi.size(), mixed m x n, grad_x n, and with kWithHessian
/// hess_x n x n, n = x.size()), and m must be at least 1. Returns C(x, xi).
/// Allocates nothing unless the program is too deep (or n, m too large)
/// for the inline buffer.
template <bool kWithHessian>
double EvaluateGradientNormJets(const ExpressionProgram& program, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& xi, GradientNormInX& out);

extern template double EvaluateGradientNormJets<true>(const ExpressionProgram&, const Eigen::VectorXd&,
                                                      const Eigen::VectorXd&, GradientNormInX&);
extern template double EvaluateGradientNormJets<false>(const ExpressionProgram&, const Eigen::VectorXd&,
                                                       const Eigen::VectorXd&, GradientNormInX&);

}  // namespace drc::internal
