#include "solvers/qp/conic_qp.h"

#include <random>

#include <gtest/gtest.h>

namespace drc {
namespace {

Eigen::SparseMatrix<double> Sparse(const Eigen::MatrixXd& dense) { return dense.sparseView(); }

ConicQp Problem(const Eigen::MatrixXd& P, const Eigen::VectorXd& q) {
  ConicQp problem;
  problem.P = Sparse(P);
  problem.q = q;
  problem.A.resize(0, q.size());
  problem.b.resize(0);
  problem.G.resize(0, q.size());
  problem.h.resize(0);
  return problem;
}

// Appends the rows lower <= C x <= upper (infinite sides skipped).
void AddInequalities(const Eigen::MatrixXd& C, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                     ConicQp* problem) {
  Eigen::MatrixXd G = Eigen::MatrixXd(problem->G);
  Eigen::VectorXd h = problem->h;
  for (Eigen::Index r = 0; r < C.rows(); ++r) {
    for (int side : {1, -1}) {
      const double bound = side > 0 ? upper[r] : -lower[r];
      if (!std::isfinite(bound)) continue;
      G.conservativeResize(G.rows() + 1, C.cols());
      G.row(G.rows() - 1) = side * C.row(r);
      h.conservativeResize(h.size() + 1);
      h[h.size() - 1] = bound;
    }
  }
  problem->G = Sparse(G);
  problem->h = h;
  problem->num_linear = static_cast<int>(G.rows());
}

// Appends the cone ||(x1, x2)|| <= 1 after the linear rows (G's rows
// (0, 0..), (-1, 0, ..), (0, -1, ..), h = (1, 0, 0)).
void AppendUnitDiscCone(ConicQp* problem) {
  const Eigen::Index n = problem->q.size();
  Eigen::MatrixXd G = Eigen::MatrixXd(problem->G);
  G.conservativeResize(G.rows() + 3, n);
  G.bottomRows(3).setZero();
  G(G.rows() - 2, 0) = -1;
  G(G.rows() - 1, 1) = -1;
  Eigen::VectorXd h(problem->h.size() + 3);
  h << problem->h, 1, 0, 0;
  problem->G = Sparse(G);
  problem->h = h;
  problem->cone_sizes = {3};
}

ConicQpSolution SolveOrDie(const ConicQp& problem, ConicQpSettings settings = {}) {
  ConicQpSolver solver;
  Status setup = solver.Setup(problem, settings);
  EXPECT_TRUE(setup.ok()) << setup.ToString();
  ConicQpSolution solution;
  EXPECT_TRUE(solver.Solve(&solution).ok());
  return solution;
}

TEST(ConicQp, BoxConstrainedProjectionIsTheClippedPoint) {
  // min 0.5 ||x - c||^2 over -1 <= x <= 1: x = clip(c).
  const Eigen::Vector3d c(2.5, -0.3, -7);
  ConicQp problem = Problem(Eigen::Matrix3d::Identity(), -c);
  AddInequalities(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1), &problem);
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  EXPECT_NEAR(solution.x[0], 1, 1e-9);
  EXPECT_NEAR(solution.x[1], -0.3, 1e-9);
  EXPECT_NEAR(solution.x[2], -1, 1e-9);
  // The active rows' multipliers are the gradient's size there: 1.5 and 6.
  EXPECT_NEAR(solution.z[0], 1.5, 1e-8);
  EXPECT_NEAR(solution.z[5], 6, 1e-8);
}

TEST(ConicQp, EqualityOnlyQpHasTheClosedFormSolution) {
  // min 0.5 x'x s.t. 1'x = 1: x = 1/n, y = -1/n.
  ConicQp problem = Problem(Eigen::Matrix4d::Identity(), Eigen::Vector4d::Zero());
  problem.A = Sparse(Eigen::RowVector4d::Ones());
  problem.b = Eigen::VectorXd::Ones(1);
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  EXPECT_TRUE(solution.x.isApprox(Eigen::Vector4d::Constant(0.25), 1e-10));
  EXPECT_NEAR(solution.y[0], -0.25, 1e-10);
}

TEST(ConicQp, LinearProgramOverASecondOrderConeReachesTheDisc) {
  // min -x1 - x2 s.t. ||(x1, x2)|| <= 2: x = (sqrt 2, sqrt 2), value -2 sqrt 2.
  ConicQp problem = Problem(Eigen::Matrix2d::Zero(), Eigen::Vector2d(-1, -1));
  Eigen::MatrixXd G(3, 2);
  G << 0, 0, -1, 0, 0, -1;
  problem.G = Sparse(G);
  problem.h = Eigen::Vector3d(2, 0, 0);
  problem.cone_sizes = {3};
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  EXPECT_NEAR(solution.x[0], std::sqrt(2.0), 1e-8);
  EXPECT_NEAR(solution.x[1], std::sqrt(2.0), 1e-8);
  EXPECT_NEAR(solution.objective, -2 * std::sqrt(2.0), 1e-8);
}

TEST(ConicQp, QuadraticObjectiveWithAConeAndLinearRows) {
  // min 0.5 ||x - (3, 4)||^2 s.t. ||x|| <= t, t <= 2.5 (variables x1, x2, t):
  // the projection of (3, 4) onto the disc of radius 2.5 is (1.5, 2).
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  P(0, 0) = P(1, 1) = 1;
  ConicQp problem = Problem(P, Eigen::Vector3d(-3, -4, 0));
  Eigen::MatrixXd G(4, 3);
  G << 0, 0, 1,    // t <= 2.5
      0, 0, -1,    // cone: (t, x1, x2)
      -1, 0, 0,  //
      0, -1, 0;
  problem.G = Sparse(G);
  problem.h = Eigen::Vector4d(2.5, 0, 0, 0);
  problem.num_linear = 1;
  problem.cone_sizes = {3};
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  EXPECT_NEAR(solution.x[0], 1.5, 1e-8);
  EXPECT_NEAR(solution.x[1], 2, 1e-8);
  EXPECT_NEAR(solution.x[2], 2.5, 1e-8);
}

TEST(ConicQp, ContradictoryBoundsArePrimalInfeasibleWithACertificate) {
  // x >= 1 and x <= 0.
  ConicQp problem = Problem(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1));
  AddInequalities(Eigen::MatrixXd::Ones(1, 1), Eigen::VectorXd::Constant(1, 1),
                  Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity()), &problem);
  AddInequalities(Eigen::MatrixXd::Ones(1, 1), Eigen::VectorXd::Constant(1, -std::numeric_limits<double>::infinity()),
                  Eigen::VectorXd::Zero(1), &problem);
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kPrimalInfeasible);
  // G'z = 0, h'z < 0, z >= 0 (independently checked).
  const Eigen::VectorXd gz = Eigen::MatrixXd(problem.G).transpose() * solution.z;
  EXPECT_LT(std::abs(gz[0]), 1e-6);
  EXPECT_LT(problem.h.dot(solution.z), 0);
  EXPECT_GE(solution.z.minCoeff(), 0);
}

TEST(ConicQp, UnboundedLinearObjectiveIsDualInfeasibleWithARay) {
  // min -x1 + 0 x2 s.t. x1 >= 0, x2 in [0, 1]: unbounded along x1.
  ConicQp problem = Problem(Eigen::Matrix2d::Zero(), Eigen::Vector2d(-1, 0));
  AddInequalities(Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero(),
                  Eigen::Vector2d(std::numeric_limits<double>::infinity(), 1), &problem);
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kDualInfeasible);
  EXPECT_GT(solution.x[0], 0.99);
  EXPECT_LT(std::abs(solution.x[1]), 1e-6);
}

TEST(ConicQp, DegenerateProblemsConverge) {
  // Duplicate rows, a zero Hessian (an LP) and a bound active at the optimum:
  // min x1 + x2 s.t. x1 + x2 >= 1 (twice), x >= 0, x1 <= 0.25: value 1.
  ConicQp problem = Problem(Eigen::Matrix2d::Zero(), Eigen::Vector2d(1, 1));
  Eigen::MatrixXd C(4, 2);
  C << 1, 1, 1, 1, 1, 0, 0, 1;
  const double inf = std::numeric_limits<double>::infinity();
  AddInequalities(C, Eigen::Vector4d(1, 1, 0, 0), Eigen::Vector4d(inf, inf, 0.25, inf), &problem);
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  EXPECT_NEAR(solution.objective, 1, 1e-8);
  EXPECT_NEAR(solution.x.sum(), 1, 1e-8);
}

TEST(ConicQp, RandomStrictlyConvexQpsSatisfyTheirKktConditions) {
  std::mt19937 random(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 2 + trial % 7, rows = 3 + trial % 11;
    Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(random); });
    const Eigen::MatrixXd P = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(random); });
    const Eigen::MatrixXd C = Eigen::MatrixXd::NullaryExpr(rows, n, [&] { return normal(random); });
    // Feasible by construction: x0 = 0 satisfies C x <= 1.
    ConicQp problem = Problem(P, q);
    AddInequalities(C, Eigen::VectorXd::Constant(rows, -std::numeric_limits<double>::infinity()),
                    Eigen::VectorXd::Ones(rows), &problem);
    const ConicQpSolution solution = SolveOrDie(problem);
    ASSERT_EQ(solution.status, ConicQpStatus::kOptimal) << trial;
    const Eigen::VectorXd slack = Eigen::VectorXd::Ones(rows) - C * solution.x;
    EXPECT_GE(slack.minCoeff(), -1e-9);
    EXPECT_GE(solution.z.minCoeff(), 0);
    EXPECT_LT((P * solution.x + q + C.transpose() * solution.z).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_LT(std::abs(slack.dot(solution.z)), 1e-8);
  }
}

TEST(ConicQp, WideRowsKeptInTheKktSystemAndNarrowOnesEliminatedGiveTheSameKktPoint) {
  // Rows of 15 entries stay in the reduced KKT system, rows of 2 are
  // eliminated; both kinds and a cone in one problem, checked against the
  // KKT conditions directly.
  std::mt19937 random(21);
  std::normal_distribution<double> normal;
  const int n = 15;
  const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(random); });
  const Eigen::MatrixXd P = M * M.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return 3 * normal(random); });
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(12, n);
  for (int r = 0; r < 6; ++r) C.row(r) = Eigen::RowVectorXd::NullaryExpr(n, [&] { return normal(random); });
  for (int r = 6; r < 12; ++r) {
    C(r, r) = 1;
    C(r, r + 1) = -0.5;
  }
  ConicQp problem = Problem(P, q);
  AddInequalities(C, Eigen::VectorXd::Constant(12, -std::numeric_limits<double>::infinity()),
                  Eigen::VectorXd::Constant(12, 0.5), &problem);
  AppendUnitDiscCone(&problem);
  const Eigen::MatrixXd G = Eigen::MatrixXd(problem.G);
  const Eigen::VectorXd h = problem.h;
  const ConicQpSolution solution = SolveOrDie(problem);
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  const Eigen::VectorXd stationarity = P * solution.x + q + G.transpose() * solution.z;
  EXPECT_LT(stationarity.lpNorm<Eigen::Infinity>(), 1e-8);
  const Eigen::VectorXd slack = h - G * solution.x;
  EXPECT_GE(slack.head(12).minCoeff(), -1e-9);
  EXPECT_GE(slack[12] - slack.tail(2).norm(), -1e-9);
  EXPECT_LT(std::abs(slack.dot(solution.z)), 1e-8);
}

TEST(ConicQp, UpdatesOfTheSameStructureSolveTheNewProblem) {
  ConicQp problem = Problem(Eigen::Matrix2d::Identity(), Eigen::Vector2d(-2, -2));
  AddInequalities(Eigen::Matrix2d::Identity(), Eigen::Vector2d::Constant(-1), Eigen::Vector2d::Constant(1), &problem);
  ConicQpSolver solver;
  ASSERT_TRUE(solver.Setup(problem, {}).ok());
  ConicQpSolution solution;
  ASSERT_TRUE(solver.Solve(&solution).ok());
  EXPECT_NEAR(solution.x[0], 1, 1e-9);
  // Shift the target inside the box, then double the Hessian's first entry.
  ASSERT_TRUE(solver.UpdateVectors(Eigen::Vector2d(-0.5, 0.2), problem.b, problem.h).ok());
  Eigen::Matrix2d P2 = Eigen::Matrix2d::Identity();
  P2(0, 0) = 2;
  ASSERT_TRUE(solver.UpdateMatrices(Sparse(P2), problem.A, problem.G).ok());
  ASSERT_TRUE(solver.Solve(&solution).ok());
  ASSERT_EQ(solution.status, ConicQpStatus::kOptimal);
  EXPECT_NEAR(solution.x[0], 0.25, 1e-9);
  EXPECT_NEAR(solution.x[1], -0.2, 1e-9);
  // A new entry outside the pattern is refused, naming the matrix.
  Eigen::Matrix2d dense = Eigen::Matrix2d::Ones();
  EXPECT_EQ(solver.UpdateMatrices(Sparse(dense), problem.A, problem.G).field(), "/P");
}

// A problem with narrow and wide linear rows and a cone, all active or
// inactive in places: min 0.5 x'Px + q'x s.t. C x <= 0.5, ||(x1, x2)|| <= 1.
ConicQp MixedProblem(std::mt19937* random, int n) {
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(*random); });
  const Eigen::MatrixXd P = M * M.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return 3 * normal(*random); });
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2 * n, n);
  for (int r = 0; r < n; ++r) C.row(r) = Eigen::RowVectorXd::NullaryExpr(n, [&] { return normal(*random); });
  for (int r = 0; r < n; ++r) C(n + r, r) = 1;
  ConicQp problem = Problem(P, q);
  AddInequalities(C, Eigen::VectorXd::Constant(2 * n, -std::numeric_limits<double>::infinity()),
                  Eigen::VectorXd::Constant(2 * n, 0.5), &problem);
  AppendUnitDiscCone(&problem);
  return problem;
}

TEST(ConicQp, WarmStartFromANearbySolutionReachesTheColdSolutionInFewerIterations) {
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  int cold_iterations = 0, warm_iterations = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const ConicQp first = MixedProblem(&random, 6 + trial);
    ConicQp second = first;
    for (Eigen::Index i = 0; i < second.q.size(); ++i) second.q[i] += 1e-3 * normal(random);
    const ConicQpSolution nearby = SolveOrDie(first);
    const ConicQpSolution cold = SolveOrDie(second);
    ASSERT_EQ(nearby.status, ConicQpStatus::kOptimal);
    ASSERT_EQ(cold.status, ConicQpStatus::kOptimal);
    ConicQpSolver solver;
    ASSERT_TRUE(solver.Setup(second, {}).ok());
    ASSERT_TRUE(solver.WarmStart(nearby.x, nearby.y, nearby.z, nearby.s, 1e-4).ok());
    ConicQpSolution warm;
    ASSERT_TRUE(solver.Solve(&warm).ok());
    ASSERT_EQ(warm.status, ConicQpStatus::kOptimal) << trial;
    // One optimum (P is positive definite): the objectives agree to the
    // gap's tolerance, the points to its square root (strong convexity).
    EXPECT_NEAR(warm.objective, cold.objective, 1e-9 * (1 + std::abs(cold.objective))) << trial;
    EXPECT_LT((warm.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-5) << trial;
    cold_iterations += cold.iterations;
    warm_iterations += warm.iterations;
    // The warm start served one solve: the next starts cold again.
    ConicQpSolution again;
    ASSERT_TRUE(solver.Solve(&again).ok());
    EXPECT_EQ(again.iterations, cold.iterations) << trial;
  }
  EXPECT_LT(warm_iterations, cold_iterations * 3 / 4) << warm_iterations << " vs " << cold_iterations;
}

TEST(ConicQp, WarmStartFromAPointOutsideTheConeStillConverges) {
  std::mt19937 random(9);
  std::normal_distribution<double> normal;
  const ConicQp problem = MixedProblem(&random, 8);
  const ConicQpSolution cold = SolveOrDie(problem);
  ASSERT_EQ(cold.status, ConicQpStatus::kOptimal);
  const Eigen::Index n = problem.q.size(), m = problem.h.size();
  ConicQpSolver solver;
  ASSERT_TRUE(solver.Setup(problem, {}).ok());
  // Negative slacks and duals, a cone vector far outside: moved inside.
  const Eigen::VectorXd s = Eigen::VectorXd::NullaryExpr(m, [&] { return 5 * normal(random); });
  const Eigen::VectorXd z = Eigen::VectorXd::NullaryExpr(m, [&] { return 5 * normal(random); });
  ASSERT_TRUE(solver.WarmStart(Eigen::VectorXd::Constant(n, 3), Eigen::VectorXd(), z, s, 1e-4).ok());
  ConicQpSolution warm;
  ASSERT_TRUE(solver.Solve(&warm).ok());
  ASSERT_EQ(warm.status, ConicQpStatus::kOptimal);
  EXPECT_NEAR(warm.objective, cold.objective, 1e-9 * (1 + std::abs(cold.objective)));
  EXPECT_LT((warm.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-5);
}

TEST(ConicQp, WarmStartRefusesWrongLengthsNamingTheMember) {
  std::mt19937 random(3);
  const ConicQp problem = MixedProblem(&random, 4);
  const Eigen::Index n = problem.q.size(), m = problem.h.size();
  ConicQpSolver solver;
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(n), z = Eigen::VectorXd::Ones(m);
  EXPECT_EQ(solver.WarmStart(x, Eigen::VectorXd(), z, z, 1e-4).code(), StatusCode::kInternal);
  ASSERT_TRUE(solver.Setup(problem, {}).ok());
  EXPECT_EQ(solver.WarmStart(Eigen::VectorXd::Zero(n + 1), Eigen::VectorXd(), z, z, 1e-4).field(), "/x");
  EXPECT_EQ(solver.WarmStart(x, Eigen::VectorXd::Zero(1), z, z, 1e-4).field(), "/y");
  EXPECT_EQ(solver.WarmStart(x, Eigen::VectorXd(), Eigen::VectorXd::Ones(m - 1), z, 1e-4).field(), "/z");
  Eigen::VectorXd bad = z;
  bad[0] = std::nan("");
  EXPECT_EQ(solver.WarmStart(x, Eigen::VectorXd(), z, bad, 1e-4).field(), "/s");
  EXPECT_EQ(solver.WarmStart(x, Eigen::VectorXd(), z, z, 0).field(), "/margin");
  // Nothing was kept: the solve starts cold and matches a fresh solver's.
  ConicQpSolution solution;
  ASSERT_TRUE(solver.Solve(&solution).ok());
  EXPECT_EQ(solution.iterations, SolveOrDie(problem).iterations);
}

TEST(ConicQp, InvalidProblemsNameTheMember) {
  ConicQp problem = Problem(Eigen::Matrix2d::Identity(), Eigen::Vector2d(1, 1));
  problem.cone_sizes = {2};
  ConicQpSolver solver;
  EXPECT_EQ(solver.Setup(problem, {}).field(), "/cone_sizes");
  problem.cone_sizes.clear();
  problem.q[1] = std::nan("");
  EXPECT_EQ(solver.Setup(problem, {}).field(), "/q");
  ConicQpSolution solution;
  EXPECT_EQ(solver.Solve(&solution).code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace drc
