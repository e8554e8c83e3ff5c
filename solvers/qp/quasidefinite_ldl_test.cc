#include "solvers/qp/quasidefinite_ldl.h"

#include <random>

#include <Eigen/LU>
#include <gtest/gtest.h>

namespace drc {
namespace {

Eigen::SparseMatrix<double> Upper(const Eigen::MatrixXd& dense) {
  Eigen::SparseMatrix<double> upper = dense.triangularView<Eigen::Upper>().toDenseMatrix().sparseView();
  // Keep every diagonal entry in the pattern, even a zero one.
  for (int i = 0; i < dense.rows(); ++i) upper.coeffRef(i, i) += 0;
  upper.makeCompressed();
  return upper;
}

TEST(QuasidefiniteLdl, SolvesARandomQuasidefiniteSystemLikeADenseSolver) {
  std::mt19937 random(3);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 5, p = 1 + trial % 4;
    Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(random); });
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + p, n + p);
    K.topLeftCorner(n, n) = M * M.transpose() + Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(p, n, [&] { return normal(random); });
    K.bottomLeftCorner(p, n) = A;
    K.topRightCorner(n, p) = A.transpose();
    K.bottomRightCorner(p, p) = -0.5 * Eigen::MatrixXd::Identity(p, p);
    std::vector<int> signs(static_cast<size_t>(n), 1);
    signs.resize(static_cast<size_t>(n + p), -1);
    const Eigen::SparseMatrix<double> upper = Upper(K);
    QuasidefiniteLdl ldl;
    ldl.Analyse(upper, signs);
    EXPECT_EQ(ldl.Factor(upper.valuePtr()), 0);
    const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(n + p, [&] { return normal(random); });
    Eigen::VectorXd x = b;
    ldl.Solve(&x);
    EXPECT_LT((x - K.lu().solve(b)).lpNorm<Eigen::Infinity>(), 1e-10) << trial;
  }
}

TEST(QuasidefiniteLdl, EliminatesTheDenseNodeOfAnArrowLast) {
  // An arrow: node 0 couples to all others. Eliminating it first fills the
  // whole factor; AMD keeps it for last, so L has one entry per leaf.
  const int size = 30;
  Eigen::MatrixXd K = 4 * Eigen::MatrixXd::Identity(size, size);
  K.row(0).setConstant(0.1);
  K.col(0).setConstant(0.1);
  K(0, 0) = size;
  QuasidefiniteLdl ldl;
  const Eigen::SparseMatrix<double> upper = Upper(K);
  ldl.Analyse(upper, std::vector<int>(size, 1));
  ldl.Factor(upper.valuePtr());
  Eigen::VectorXd x = Eigen::VectorXd::Ones(size);
  ldl.Solve(&x);
  EXPECT_LT((K * x - Eigen::VectorXd::Ones(size)).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ(ldl.factor_nonzeros(), size - 1);
}

TEST(QuasidefiniteLdl, RegularizesACancelledPivotInsteadOfFailing) {
  // Two identical dual rows of a system with a tiny primal pivot: the second
  // dual pivot cancels to (almost) zero; the factorization regularizes it.
  Eigen::MatrixXd K(3, 3);
  K << 1e-9, 1, 1,  //
      1, -1e-10, 0,  //
      1, 0, -1e-10;
  const Eigen::SparseMatrix<double> upper = Upper(K);
  QuasidefiniteLdl ldl;
  ldl.Analyse(upper, {1, -1, -1});
  EXPECT_GE(ldl.Factor(upper.valuePtr()), 0);
  Eigen::VectorXd x = Eigen::Vector3d(1, 2, 2);
  ldl.Solve(&x);
  EXPECT_TRUE(x.allFinite());
}

// A Kernel DRC stage's KKT block in miniature: `rows` dual rows dense over
// `dense` primal variables, a second-order cone's dense block coupled
// one-to-one to `cone` of them, and a chain of `chain` states coupled to
// the first primal variable. Random values, quasi-definite by construction.
Eigen::MatrixXd StageLikeSystem(int rows, int dense, int cone, int chain, std::mt19937* random,
                                std::vector<int>* signs) {
  std::normal_distribution<double> normal;
  const int n = dense + chain, size = n + rows + cone;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(size, size);
  K.topLeftCorner(n, n).diagonal().setConstant(1.0);
  for (int i = 0; i + 1 < chain; ++i) K(dense + i, dense + i + 1) = K(dense + i + 1, dense + i) = 0.3;
  if (chain > 0) K(0, dense) = K(dense, 0) = 0.2;
  for (int r = 0; r < rows; ++r) {
    for (int j = 0; j < dense; ++j) K(n + r, j) = K(j, n + r) = normal(*random);
    K(n + r, n + r) = -(0.1 + std::abs(normal(*random)));
  }
  const Eigen::MatrixXd V = Eigen::MatrixXd::NullaryExpr(cone, cone, [&] { return normal(*random); });
  K.bottomRightCorner(cone, cone) = -(V * V.transpose() + Eigen::MatrixXd::Identity(cone, cone));
  for (int i = 0; i < cone; ++i) K(n + rows + i, i) = K(i, n + rows + i) = -1;
  signs->assign(static_cast<size_t>(n), 1);
  signs->resize(static_cast<size_t>(size), -1);
  return K;
}

TEST(QuasidefiniteLdl, SupernodalFactorSolvesStageLikeSystemsLikeADenseSolver) {
  // Sibling rows (more than one supernode's width of them), a cone's
  // growing pattern and a chain, refactored with new values each trial.
  std::mt19937 random(11);
  std::normal_distribution<double> normal;
  for (const int rows : {5, 40, 150}) {
    std::vector<int> signs;
    const Eigen::MatrixXd first = StageLikeSystem(rows, 12, 8, 6, &random, &signs);
    const Eigen::SparseMatrix<double> pattern = Upper(first);
    QuasidefiniteLdl ldl;
    ldl.Analyse(pattern, signs);
    EXPECT_LT(ldl.supernodes(), pattern.rows()) << rows;
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::MatrixXd K = StageLikeSystem(rows, 12, 8, 6, &random, &signs);
      const Eigen::SparseMatrix<double> upper = Upper(K);
      ASSERT_EQ(upper.nonZeros(), pattern.nonZeros());
      EXPECT_EQ(ldl.Factor(upper.valuePtr()), 0);
      const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(K.rows(), [&] { return normal(random); });
      Eigen::VectorXd x = b;
      ldl.Solve(&x);
      EXPECT_LT((x - K.lu().solve(b)).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + b.lpNorm<Eigen::Infinity>()))
          << rows << " " << trial;
    }
  }
}

TEST(QuasidefiniteLdl, CountsTheFactorsTrueNonzerosNotTheStoredZeros) {
  // A dense block of 70 (two supernodes of at most 64): L's strict lower
  // triangle, 70 * 69 / 2 entries, all of them stored.
  const int size = 70;
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(size, size, [&] { return normal(random); });
  const Eigen::MatrixXd K = M * M.transpose() + Eigen::MatrixXd::Identity(size, size);
  const Eigen::SparseMatrix<double> upper = Upper(K);
  QuasidefiniteLdl ldl;
  ldl.Analyse(upper, std::vector<int>(size, 1));
  EXPECT_EQ(ldl.factor_nonzeros(), size * (size - 1) / 2);
  EXPECT_EQ(ldl.supernodes(), 2);
  EXPECT_EQ(ldl.Factor(upper.valuePtr()), 0);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(size, -1, 1);
  Eigen::VectorXd x = b;
  ldl.Solve(&x);
  EXPECT_LT((K * x - b).lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(QuasidefiniteLdl, RegularizesEachCancelledPivotOfDuplicateSiblingRows) {
  // Ten copies of one dual row over a primal block with a zero Hessian.
  // The rows (siblings, one supernode) are eliminated first and fill the
  // primal block with 10 g g' / 1e-8, a rank-one matrix: after its first
  // pivot the other n - 1 cancel to rounding. The factorization replaces
  // them instead of dividing by them, and the solve stays finite.
  const int n = 3, rows = 10, size = n + rows;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(size, size);
  for (int r = 0; r < rows; ++r) {
    K(n + r, n + r) = -1e-8;
    for (int j = 0; j < n; ++j) K(n + r, j) = K(j, n + r) = j + 1.0;
  }
  std::vector<int> signs(static_cast<size_t>(n), 1);
  signs.resize(static_cast<size_t>(size), -1);
  const Eigen::SparseMatrix<double> upper = Upper(K);
  QuasidefiniteLdl ldl;
  ldl.Analyse(upper, signs);
  const int regularized = ldl.Factor(upper.valuePtr());
  EXPECT_GE(regularized, 1);
  EXPECT_LE(regularized, n - 1);
  // The regularized system is K plus small diagonal terms: its solution of
  // a consistent right-hand side (K times ones) stays finite.
  Eigen::VectorXd x = K * Eigen::VectorXd::Ones(size);
  ldl.Solve(&x);
  EXPECT_TRUE(x.allFinite());
}

TEST(QuasidefiniteLdl, HandlesAnEmptySystem) {
  Eigen::SparseMatrix<double> empty(0, 0);
  empty.makeCompressed();
  QuasidefiniteLdl ldl;
  ldl.Analyse(empty, {});
  EXPECT_EQ(ldl.Factor(empty.valuePtr()), 0);
  EXPECT_EQ(ldl.supernodes(), 0);
  Eigen::VectorXd x(0);
  ldl.Solve(&x);
  EXPECT_EQ(x.size(), 0);
}

}  // namespace
}  // namespace drc
