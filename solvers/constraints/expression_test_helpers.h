#pragma once

// Helpers shared by the expression tests (expression_*_test.cc,
// expression_constraint_test.cc): compiling or creating that must succeed,
// one-entry vectors, seeded dual numbers, finite differences.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "solvers/constraints/expression.h"
#include "solvers/constraints/expression_constraint.h"

namespace drc::expression_testing {

inline CompiledExpression MustCompile(const std::string& text, int num_x, int num_xi,
                               const ExpressionLimits& limits = {}) {
  StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(text, num_x, num_xi, limits);
  EXPECT_TRUE(compiled.ok()) << text << ": " << compiled.status().ToString();
  if (!compiled.ok()) return CompiledExpression::Compile("0", 0, 0).value();
  return std::move(compiled).value();
}

inline std::unique_ptr<ExpressionConstraint> MustCreate(const std::string& text, int num_decision, int num_uncertain) {
  auto created = ExpressionConstraint::Create(text, num_decision, num_uncertain);
  EXPECT_TRUE(created.ok()) << text << ": " << created.status().ToString();
  if (!created.ok()) return std::move(ExpressionConstraint::Create("0", 1, 0)).value();
  return std::move(created).value();
}

inline double EvaluateText(const std::string& text, const Eigen::VectorXd& x, const Eigen::VectorXd& xi) {
  return MustCompile(text, static_cast<int>(x.size()), static_cast<int>(xi.size())).Evaluate(x, xi);
}

// Central differences of a vector function; its Jacobian is rows x at.size().
inline Eigen::MatrixXd FiniteDifferenceJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                         const Eigen::VectorXd& at, double step) {
  const Eigen::Index rows = f(at).size();
  Eigen::MatrixXd jacobian(rows, at.size());
  for (Eigen::Index i = 0; i < at.size(); ++i) {
    Eigen::VectorXd plus = at, minus = at;
    plus[i] += step;
    minus[i] -= step;
    jacobian.col(i) = (f(plus) - f(minus)) / (2 * step);
  }
  return jacobian;
}

inline Eigen::VectorXd AsVector(double v) { return Eigen::VectorXd::Constant(1, v); }

// A one-entry vector of any scalar (a bare Constant() would give an
// expression that does not deduce Evaluate's scalar type).
template <typename T>
VectorX<T> Single(const T& v) {
  return VectorX<T>::Constant(1, v);
}

inline void ExpectClose(const Eigen::MatrixXd& exact, const Eigen::MatrixXd& approximate, double tolerance,
                 const std::string& what) {
  ASSERT_EQ(exact.rows(), approximate.rows()) << what;
  ASSERT_EQ(exact.cols(), approximate.cols()) << what;
  for (Eigen::Index i = 0; i < exact.rows(); ++i) {
    for (Eigen::Index j = 0; j < exact.cols(); ++j) {
      EXPECT_NEAR(exact(i, j), approximate(i, j), tolerance * (1 + std::abs(exact(i, j))))
          << what << " (" << i << ", " << j << ")";
    }
  }
}

// One variable seeded at every level, so that derivatives()[0] chains give
// f', f'' and f'''.
inline AutoDiff Seed1(double v) { return AutoDiff(v, Eigen::VectorXd::Ones(1)); }
inline AutoDiff2 Seed2(double v) {
  return AutoDiff2(Seed1(v), Single(AutoDiff(1, Eigen::VectorXd::Zero(1))));
}
inline AutoDiff3 Seed3(double v) {
  const AutoDiff2 one(AutoDiff(1, Eigen::VectorXd::Zero(1)),
                      Single(AutoDiff(0, Eigen::VectorXd::Zero(1))));
  return AutoDiff3(Seed2(v), Single(one));
}

inline std::string Repeat(const std::string& piece, int times) {
  std::string out;
  for (int i = 0; i < times; ++i) out += piece;
  return out;
}

}  // namespace drc::expression_testing
