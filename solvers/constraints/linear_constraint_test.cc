#include "solvers/constraints/linear_constraint.h"

#include <gtest/gtest.h>

#include "solvers/constraints/constraint_derivatives.h"

namespace drc {
namespace {

TEST(LinearConstraint, EvaluatesAndDifferentiates) {
  auto c = LinearConstraint::Create(Eigen::Vector2d(1, -2), Eigen::Vector2d(3, 4), 0.5);
  ASSERT_TRUE(c.ok());
  const Eigen::Vector2d x(0.3, 0.7), xi(-1, 2);
  EXPECT_DOUBLE_EQ((*c)->Eval(x, xi), 0.3 - 1.4 - 3 + 8 - 0.5);
  const ConstraintGradients g = EvalGradients(**c, x, xi);
  EXPECT_DOUBLE_EQ(g.grad_x[1], -2);
  EXPECT_DOUBLE_EQ(g.grad_xi[0], 3);
  const GradientNormInX r = EvalGradientNorm(**c, x, xi, true);
  EXPECT_DOUBLE_EQ(r.norm, 5);
  EXPECT_DOUBLE_EQ(r.hess_x.norm(), 0);
}

TEST(LinearConstraint, GDefaultsToA) {
  auto c = LinearConstraint::Create(Eigen::Vector2d(1, 2), Eigen::VectorXd(), 1);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ((*c)->num_uncertain(), 2);
  EXPECT_DOUBLE_EQ((*c)->g()[1], 2);
}

TEST(LinearConstraint, RejectsNonFinite) {
  auto c = LinearConstraint::Create(Eigen::Vector2d(1, NAN), Eigen::VectorXd(), 1);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().field(), "/a");
}

}  // namespace
}  // namespace drc
