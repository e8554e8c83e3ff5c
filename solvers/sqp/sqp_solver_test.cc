#include "solvers/sqp/sqp_solver.h"

#include <functional>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "solvers/nlp/ipopt_solver.h"

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// A small NLP with dense derivatives given as functions.
class DenseProgram : public NonlinearProgram {
 public:
  int n = 0, m = 0;
  Eigen::VectorXd w_lower, w_upper, g_lower, g_upper, start;
  std::function<double(const Eigen::VectorXd&)> f;
  std::function<Eigen::VectorXd(const Eigen::VectorXd&)> gradient;
  std::function<Eigen::MatrixXd(const Eigen::VectorXd&)> objective_hessian;
  std::function<Eigen::VectorXd(const Eigen::VectorXd&)> g;
  std::function<Eigen::MatrixXd(const Eigen::VectorXd&)> jacobian;
  /// Hessian of row r of g.
  std::function<Eigen::MatrixXd(const Eigen::VectorXd&, int)> row_hessian;
  std::vector<SecondOrderConeRow> cones;

  int num_variables() const override { return n; }
  int num_constraints() const override { return m; }
  void Bounds(Eigen::VectorXd* wl, Eigen::VectorXd* wu, Eigen::VectorXd* gl, Eigen::VectorXd* gu) const override {
    *wl = w_lower;
    *wu = w_upper;
    *gl = g_lower;
    *gu = g_upper;
  }
  Eigen::VectorXd InitialGuess() const override { return start; }
  std::vector<SparseEntry> JacobianStructure() const override {
    std::vector<SparseEntry> entries;
    for (int r = 0; r < m; ++r) {
      for (int c = 0; c < n; ++c) entries.push_back({r, c});
    }
    return entries;
  }
  std::vector<SparseEntry> HessianStructure() const override {
    std::vector<SparseEntry> entries;
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c <= r; ++c) entries.push_back({r, c});
    }
    return entries;
  }
  bool Objective(const Eigen::VectorXd& w, double* value) const override {
    *value = f(w);
    return true;
  }
  bool ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* out) const override {
    *out = gradient(w);
    return true;
  }
  bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const override {
    *values = m > 0 ? g(w) : Eigen::VectorXd();
    return true;
  }
  bool JacobianValues(const Eigen::VectorXd& w, double* values) const override {
    if (m == 0) return true;
    const Eigen::MatrixXd J = jacobian(w);
    for (int r = 0; r < m; ++r) {
      for (int c = 0; c < n; ++c) *values++ = J(r, c);
    }
    return true;
  }
  bool HessianValues(const Eigen::VectorXd& w, double factor, const Eigen::VectorXd& multipliers,
                     double* values) const override {
    Eigen::MatrixXd H = factor * objective_hessian(w);
    for (int r = 0; r < m; ++r) {
      if (multipliers[r] != 0 && row_hessian) H += multipliers[r] * row_hessian(w, r);
    }
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c <= r; ++c) *values++ = H(r, c);
    }
    return true;
  }
  std::vector<SecondOrderConeRow> SecondOrderConeRows() const override { return cones; }
};

// 0.5 w'Pw + q'w subject to lower <= C w <= upper and box bounds.
DenseProgram QuadraticProgram(const Eigen::MatrixXd& P, const Eigen::VectorXd& q, const Eigen::MatrixXd& C,
                              const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  DenseProgram program;
  program.n = static_cast<int>(q.size());
  program.m = static_cast<int>(C.rows());
  program.w_lower = Eigen::VectorXd::Constant(program.n, -kInfinity);
  program.w_upper = Eigen::VectorXd::Constant(program.n, kInfinity);
  program.g_lower = lower;
  program.g_upper = upper;
  program.start = Eigen::VectorXd::Zero(program.n);
  program.f = [P, q](const Eigen::VectorXd& w) { return 0.5 * w.dot(P * w) + q.dot(w); };
  program.gradient = [P, q](const Eigen::VectorXd& w) -> Eigen::VectorXd { return P * w + q; };
  program.objective_hessian = [P](const Eigen::VectorXd&) { return P; };
  program.g = [C](const Eigen::VectorXd& w) -> Eigen::VectorXd { return C * w; };
  program.jacobian = [C](const Eigen::VectorXd&) { return C; };
  program.row_hessian = [n = program.n](const Eigen::VectorXd&, int) { return Eigen::MatrixXd::Zero(n, n); };
  return program;
}

// min x1 + x2 s.t. x1^2 + x2^2 = 2, from (-0.5, -0.2): x = (-1, -1).
DenseProgram CircleEquality() {
  DenseProgram program;
  program.n = 2;
  program.m = 1;
  program.w_lower = Eigen::Vector2d::Constant(-kInfinity);
  program.w_upper = Eigen::Vector2d::Constant(kInfinity);
  program.g_lower = program.g_upper = Eigen::VectorXd::Constant(1, 2);
  program.start = Eigen::Vector2d(-0.5, -0.2);
  program.f = [](const Eigen::VectorXd& w) { return w.sum(); };
  program.gradient = [](const Eigen::VectorXd&) -> Eigen::VectorXd { return Eigen::Vector2d::Ones(); };
  program.objective_hessian = [](const Eigen::VectorXd&) { return Eigen::MatrixXd(Eigen::Matrix2d::Zero()); };
  program.g = [](const Eigen::VectorXd& w) { return Eigen::VectorXd::Constant(1, w.squaredNorm()); };
  program.jacobian = [](const Eigen::VectorXd& w) { return Eigen::MatrixXd(2 * w.transpose()); };
  program.row_hessian = [](const Eigen::VectorXd&, int) { return Eigen::MatrixXd(2 * Eigen::Matrix2d::Identity()); };
  return program;
}

NlpSolution SolveWithSqp(const NonlinearProgram& program, SqpOptions options = {}) {
  SqpSolver solver;
  NlpSolution solution;
  const Status status = solver.Solve(program, options, nullptr, &solution);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return solution;
}

NlpSolution SolveWithIpopt(const NonlinearProgram& program) {
  IpoptSolver solver;
  NlpSolution solution;
  IpoptOptions options;
  options.tolerance = 1e-10;
  EXPECT_TRUE(solver.Solve(program, options, nullptr, &solution).ok());
  return solution;
}

TEST(SqpSolver, ProjectionOntoTheUnitDiscHasTheClosedForm) {
  // min (x1 - 1)^2 + (x2 - 2)^2 s.t. x1^2 + x2^2 <= 1: x = (1, 2) / sqrt 5.
  DenseProgram program;
  program.n = 2;
  program.m = 1;
  program.w_lower = Eigen::Vector2d::Constant(-kInfinity);
  program.w_upper = Eigen::Vector2d::Constant(kInfinity);
  program.g_lower = Eigen::VectorXd::Constant(1, -kInfinity);
  program.g_upper = Eigen::VectorXd::Constant(1, 1);
  program.start = Eigen::Vector2d::Zero();
  const Eigen::Vector2d target(1, 2);
  program.f = [target](const Eigen::VectorXd& w) { return (w - target).squaredNorm(); };
  program.gradient = [target](const Eigen::VectorXd& w) -> Eigen::VectorXd { return 2 * (w - target); };
  program.objective_hessian = [](const Eigen::VectorXd&) { return Eigen::MatrixXd(2 * Eigen::Matrix2d::Identity()); };
  program.g = [](const Eigen::VectorXd& w) { return Eigen::VectorXd::Constant(1, w.squaredNorm()); };
  program.jacobian = [](const Eigen::VectorXd& w) { return Eigen::MatrixXd(2 * w.transpose()); };
  program.row_hessian = [](const Eigen::VectorXd&, int) { return Eigen::MatrixXd(2 * Eigen::Matrix2d::Identity()); };
  const NlpSolution solution = SolveWithSqp(program);
  ASSERT_EQ(solution.status, SolveStatus::kOptimal) << solution.backend_status;
  EXPECT_EQ(solution.solver, "sqp");
  EXPECT_NEAR(solution.w[0], 1 / std::sqrt(5.0), 1e-8);
  EXPECT_NEAR(solution.w[1], 2 / std::sqrt(5.0), 1e-8);
  // lambda = sqrt 5 - 1 from 2 (x - target) + 2 lambda x = 0.
  EXPECT_NEAR(solution.constraint_multipliers[0], std::sqrt(5.0) - 1, 1e-7);
  EXPECT_LE(solution.kkt_residual, 1e-8);
}

TEST(SqpSolver, NonlinearEqualityConvergesToTheMinimizer) {
  const DenseProgram program = CircleEquality();
  const NlpSolution solution = SolveWithSqp(program);
  ASSERT_EQ(solution.status, SolveStatus::kOptimal) << solution.backend_status;
  EXPECT_NEAR(solution.w[0], -1, 1e-8);
  EXPECT_NEAR(solution.w[1], -1, 1e-8);
}

TEST(SqpSolver, ConcaveObjectiveIsConvexifiedAndReachesTheBound) {
  // min -x^2 on [-1, 2] from 0.5: the local minimizer the descent reaches is x = 2.
  DenseProgram program;
  program.n = 1;
  program.m = 0;
  program.w_lower = Eigen::VectorXd::Constant(1, -1);
  program.w_upper = Eigen::VectorXd::Constant(1, 2);
  program.g_lower = program.g_upper = Eigen::VectorXd();
  program.start = Eigen::VectorXd::Constant(1, 0.5);
  program.f = [](const Eigen::VectorXd& w) { return -w.squaredNorm(); };
  program.gradient = [](const Eigen::VectorXd& w) -> Eigen::VectorXd { return -2 * w; };
  program.objective_hessian = [](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, -2); };
  const NlpSolution solution = SolveWithSqp(program);
  ASSERT_EQ(solution.status, SolveStatus::kOptimal) << solution.backend_status;
  EXPECT_NEAR(solution.w[0], 2, 1e-9);
  EXPECT_NEAR(solution.bound_upper_multipliers[0], 4, 1e-7);
}

TEST(SqpSolver, RandomConvexQpsMatchIpopt) {
  std::mt19937 random(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 2 + trial % 6, rows = 2 + trial % 9;
    const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(random); });
    const Eigen::MatrixXd P = M * M.transpose() + 0.05 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(random); });
    const Eigen::MatrixXd C = Eigen::MatrixXd::NullaryExpr(rows, n, [&] { return normal(random); });
    Eigen::VectorXd lower = Eigen::VectorXd::Constant(rows, -kInfinity), upper = Eigen::VectorXd::Ones(rows);
    if (trial % 3 == 0) lower[0] = upper[0] = 0.3;  // one equality
    const DenseProgram program = QuadraticProgram(P, q, C, lower, upper);
    const NlpSolution sqp = SolveWithSqp(program);
    const NlpSolution ipopt = SolveWithIpopt(program);
    ASSERT_EQ(sqp.status, SolveStatus::kOptimal) << trial << " " << sqp.backend_status;
    ASSERT_EQ(ipopt.status, SolveStatus::kOptimal) << trial;
    EXPECT_NEAR(sqp.objective, ipopt.objective, 1e-6 * (1 + std::abs(ipopt.objective))) << trial;
    EXPECT_LT((sqp.w - ipopt.w).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    EXPECT_LE(sqp.iterations, 3) << trial;  // a QP is one subproblem (plus the check)
  }
}

TEST(SqpSolver, RandomSecondOrderConeProgramsMatchIpoptsSmoothedForm) {
  // min c'x + t s.t. ||x - x0|| <= t, t <= 5, |x| <= 3: a cone row in the
  // smoothed form Ipopt sees, exact for the SQP.
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 10; ++trial) {
    const int k = 2 + trial % 4;
    DenseProgram program;
    program.n = k + 1;  // x, t
    program.m = 1;
    program.w_lower = Eigen::VectorXd::Constant(k + 1, -3);
    program.w_upper = Eigen::VectorXd::Constant(k + 1, 3);
    program.w_lower[k] = 0;
    program.w_upper[k] = 5;
    program.g_lower = Eigen::VectorXd::Constant(1, -kInfinity);
    program.g_upper = Eigen::VectorXd::Zero(1);
    program.start = Eigen::VectorXd::Zero(k + 1);
    program.start[k] = 1;
    const Eigen::VectorXd c = 0.5 * Eigen::VectorXd::NullaryExpr(k, [&] { return normal(random); });
    // Rows of ||x|| <= t around x0 = 0 (the cone is on the variables).
    program.f = [c, k](const Eigen::VectorXd& w) { return c.dot(w.head(k)) + 1.5 * w[k]; };
    program.gradient = [c, k](const Eigen::VectorXd&) -> Eigen::VectorXd {
      Eigen::VectorXd grad(k + 1);
      grad << c, 1.5;
      return grad;
    };
    program.objective_hessian = [k](const Eigen::VectorXd&) { return Eigen::MatrixXd::Zero(k + 1, k + 1); };
    const double delta = 1e-8;
    program.g = [k, delta](const Eigen::VectorXd& w) {
      return Eigen::VectorXd::Constant(1, std::sqrt(w.head(k).squaredNorm() + delta * delta) - w[k]);
    };
    program.jacobian = [k, delta](const Eigen::VectorXd& w) {
      Eigen::MatrixXd J(1, k + 1);
      J << w.head(k).transpose() / std::sqrt(w.head(k).squaredNorm() + delta * delta), -1;
      return J;
    };
    program.row_hessian = [k, delta](const Eigen::VectorXd& w, int) {
      const double s = std::sqrt(w.head(k).squaredNorm() + delta * delta);
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(k + 1, k + 1);
      H.topLeftCorner(k, k) = (Eigen::MatrixXd::Identity(k, k) - w.head(k) * w.head(k).transpose() / (s * s)) / s;
      return H;
    };
    SecondOrderConeRow cone;
    cone.row = 0;
    for (int j = 0; j < k; ++j) cone.vector_variables.push_back(j);
    cone.bound_variable = k;
    program.cones = {cone};
    const NlpSolution sqp = SolveWithSqp(program);
    const NlpSolution ipopt = SolveWithIpopt(program);
    ASSERT_EQ(sqp.status, SolveStatus::kOptimal) << trial << " " << sqp.backend_status;
    ASSERT_EQ(ipopt.status, SolveStatus::kOptimal) << trial;
    EXPECT_NEAR(sqp.objective, ipopt.objective, 1e-6) << trial;
    EXPECT_LT((sqp.w - ipopt.w).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
  }
}

// The QP iterations an SQP log (print_level > 0) records.
int QpIterationsInLog(const std::string& log) {
  int total = 0;
  for (size_t at = log.find(" after "); at != std::string::npos; at = log.find(" after ", at + 1)) {
    if (log.compare(at >= 7 ? at - 7 : 0, 7, "optimal") == 0) total += std::stoi(log.substr(at + 7));
  }
  return total;
}

TEST(SqpSolver, WarmStartedSubproblemsGiveTheColdAnswerInFewerQpIterations) {
  // A QP with many inequality rows, solved once, then perturbed and solved
  // again from the first answer: with the QP started from its multipliers
  // (warm_start_qp) and from the QP's own cold start, the same optimum.
  std::mt19937 random(17);
  std::normal_distribution<double> normal;
  int warm_total = 0, cold_total = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const int n = 6 + trial, rows = 30;
    const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(random); });
    const Eigen::MatrixXd P = M * M.transpose() + 0.05 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return 3 * normal(random); });
    const Eigen::MatrixXd C = Eigen::MatrixXd::NullaryExpr(rows, n, [&] { return normal(random); });
    const Eigen::VectorXd lower = Eigen::VectorXd::Constant(rows, -kInfinity), upper = Eigen::VectorXd::Ones(rows);
    const NlpSolution first = SolveWithSqp(QuadraticProgram(P, q, C, lower, upper));
    ASSERT_EQ(first.status, SolveStatus::kOptimal) << trial;
    const Eigen::VectorXd nearby_q = q + 0.01 * Eigen::VectorXd::NullaryExpr(n, [&] { return normal(random); });
    const DenseProgram program = QuadraticProgram(P, nearby_q, C, lower, upper);
    const NlpWarmStart warm_start = first.AsWarmStart();
    NlpSolution answers[2];
    for (bool warm : {true, false}) {
      SqpSolver solver;
      SqpOptions options;
      options.warm_start_qp = warm;
      options.print_level = 1;
      ASSERT_TRUE(solver.Solve(program, options, &warm_start, &answers[warm ? 0 : 1]).ok());
    }
    const NlpSolution ipopt = SolveWithIpopt(program);
    for (const NlpSolution& answer : answers) {
      ASSERT_EQ(answer.status, SolveStatus::kOptimal) << trial << " " << answer.backend_status;
      EXPECT_NEAR(answer.objective, ipopt.objective, 1e-7 * (1 + std::abs(ipopt.objective))) << trial;
      EXPECT_LT((answer.w - ipopt.w).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    }
    warm_total += QpIterationsInLog(answers[0].log);
    cold_total += QpIterationsInLog(answers[1].log);
  }
  EXPECT_GT(cold_total, 0);
  EXPECT_LT(warm_total, cold_total) << warm_total << " vs " << cold_total;
}

// Solves `program` with the SQP's option `flag` on (answers[0]) and off
// (answers[1]), each with its log, and checks both against Ipopt's optimum.
void SolveWithAndWithout(const DenseProgram& program, bool SqpOptions::*flag, int trial, NlpSolution* answers) {
  for (bool on : {true, false}) {
    SqpOptions options;
    options.*flag = on;
    options.print_level = 1;
    answers[on ? 0 : 1] = SolveWithSqp(program, options);
  }
  const NlpSolution ipopt = SolveWithIpopt(program);
  ASSERT_EQ(ipopt.status, SolveStatus::kOptimal) << trial;
  for (int k = 0; k < 2; ++k) {
    const NlpSolution& answer = answers[k];
    ASSERT_EQ(answer.status, SolveStatus::kOptimal) << trial << " " << answer.backend_status << answer.log;
    EXPECT_NEAR(answer.objective, ipopt.objective, 1e-7 * (1 + std::abs(ipopt.objective))) << trial;
    EXPECT_LT((answer.w - ipopt.w).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
  }
}

TEST(SqpSolver, InexactColdSubproblemsReachTheExactAnswerInFewerQpIterations) {
  // min sum exp(w_i) + q'w subject to 30 random rows C w <= 1, from w = 0:
  // a nonlinear objective, so the SQP takes several iterations. Its QPs
  // solved to 1e-2 of the KKT residual (inexact_cold_qps) or exactly, the
  // same optimum as Ipopt's.
  std::mt19937 random(23);
  std::normal_distribution<double> normal;
  int inexact_total = 0, exact_total = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 5 + trial, rows = 30;
    DenseProgram program = QuadraticProgram(Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n),
                                            Eigen::MatrixXd::NullaryExpr(rows, n, [&] { return normal(random); }),
                                            Eigen::VectorXd::Constant(rows, -kInfinity), Eigen::VectorXd::Ones(rows));
    const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return 4 * normal(random); });
    program.f = [q](const Eigen::VectorXd& w) { return w.array().exp().sum() + q.dot(w); };
    program.gradient = [q](const Eigen::VectorXd& w) -> Eigen::VectorXd { return w.array().exp().matrix() + q; };
    program.objective_hessian = [](const Eigen::VectorXd& w) -> Eigen::MatrixXd {
      return w.array().exp().matrix().asDiagonal();
    };
    NlpSolution answers[2];
    ASSERT_NO_FATAL_FAILURE(SolveWithAndWithout(program, &SqpOptions::inexact_cold_qps, trial, answers));
    inexact_total += QpIterationsInLog(answers[0].log);
    exact_total += QpIterationsInLog(answers[1].log);
  }
  EXPECT_LT(inexact_total, exact_total) << inexact_total << " vs " << exact_total;
}

TEST(SqpSolver, ViolatedIteratesStartTheirQpsFromTheMultipliersInFewerQpIterations) {
  // min 0.5 ||w||^2 + q'w subject to 20 convex rows
  // sum_j exp(a_rj w_j) <= n + 1, from w = 0 (feasible): a full SQP step leaves the rows' curvature violated, so
  // later QPs start from points well off feasibility (the second QP of a
  // cold MPC step's). Started from the SQP's multipliers, moved inside by a
  // margin that grows with the violation, they reach Ipopt's optimum in at
  // most two thirds of the QP iterations they take from the QP's own cold
  // start.
  std::mt19937 random(31);
  std::normal_distribution<double> normal;
  int warm_total = 0, cold_total = 0;
  double largest_later_violation = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 4 + trial, rows = 20;
    const Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(rows, n, [&] { return normal(random); });
    const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return 3 * normal(random); });
    DenseProgram program = QuadraticProgram(Eigen::MatrixXd::Identity(n, n), q, Eigen::MatrixXd::Zero(rows, n),
                                            Eigen::VectorXd::Constant(rows, -kInfinity),
                                            Eigen::VectorXd::Constant(rows, n + 1.0));
    program.g = [a](const Eigen::VectorXd& w) -> Eigen::VectorXd {
      return (a.array().rowwise() * w.transpose().array()).exp().rowwise().sum();
    };
    program.jacobian = [a](const Eigen::VectorXd& w) -> Eigen::MatrixXd {
      return a.array() * (a.array().rowwise() * w.transpose().array()).exp();
    };
    program.row_hessian = [a](const Eigen::VectorXd& w, int r) -> Eigen::MatrixXd {
      const Eigen::ArrayXd row = a.row(r).transpose().array();
      return (row.square() * (row * w.array()).exp()).matrix().asDiagonal();
    };
    NlpSolution answers[2];
    ASSERT_NO_FATAL_FAILURE(SolveWithAndWithout(program, &SqpOptions::warm_start_qp, trial, answers));
    // The violation of the iterate after the first step ("sqp   1 ... viol").
    const std::string& log = answers[0].log;
    if (const size_t line = log.find("sqp   1 "); line != std::string::npos) {
      largest_later_violation = std::max(largest_later_violation, std::stod(log.substr(log.find("viol ", line) + 5)));
    }
    warm_total += QpIterationsInLog(answers[0].log);
    cold_total += QpIterationsInLog(answers[1].log);
  }
  EXPECT_GT(largest_later_violation, 1e-2) << "no later QP started from a violated point";
  // 97 against 161; with the fixed margin of 1e-4 alone, 110.
  EXPECT_LE(3 * warm_total, 2 * cold_total) << warm_total << " vs " << cold_total;
}

TEST(SqpSolver, ContradictoryLinearRowsAreInfeasible) {
  Eigen::MatrixXd C(2, 1);
  C << 1, 1;
  const DenseProgram program = QuadraticProgram(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1), C,
                                                Eigen::Vector2d(1, -kInfinity), Eigen::Vector2d(kInfinity, 0));
  const NlpSolution solution = SolveWithSqp(program);
  EXPECT_EQ(solution.status, SolveStatus::kInfeasible) << solution.backend_status;
}

TEST(SqpSolver, RealTimeIterationStopsAfterTheGivenCountWithItsResidual) {
  const DenseProgram program = CircleEquality();
  SqpOptions options;
  options.real_time_iterations = 1;
  const NlpSolution one = SolveWithSqp(program, options);
  EXPECT_EQ(one.iterations, 1);
  EXPECT_EQ(one.status, SolveStatus::kIterationLimit);
  EXPECT_GT(one.kkt_residual, options.tolerance);
  const NlpSolution converged = SolveWithSqp(program);
  EXPECT_LT(converged.kkt_residual, one.kkt_residual);
}

TEST(SqpSolver, BadOptionsAreRefusedWithTheField) {
  const DenseProgram program = QuadraticProgram(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1),
                                                Eigen::MatrixXd(0, 1), Eigen::VectorXd(), Eigen::VectorXd());
  SqpSolver solver;
  NlpSolution solution;
  SqpOptions options;
  options.time_limit_s = 0;
  const Status status = solver.Solve(program, options, nullptr, &solution);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "/options");
}

}  // namespace
}  // namespace drc
