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

}  // namespace
}  // namespace drc
