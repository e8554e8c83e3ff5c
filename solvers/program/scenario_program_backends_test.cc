// Property-style agreement of the two NLP backends on ScenarioPrograms:
// random feasible convex programs (a strictly convex quadratic objective,
// box bounds, plain linear rows and an equality, a robust linear and a
// robust convex expression constraint over random scenarios) are solved by
// the SQP and by Ipopt, each chosen explicitly (kAuto's fallback would hide
// an SQP failure), and each answer is the other's independent check. Then
// infeasible programs, and degenerate ones (duplicate rows, zero Hessian, a
// bound active at the start).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/program/scenario_program.h"

namespace drc {
namespace {

constexpr double kAgreement = 1e-6;
constexpr double kInf = std::numeric_limits<double>::infinity();

SolverOptions Options(SolverChoice solver) {
  SolverOptions options;
  options.solver = solver;
  options.tolerance = 1e-10;
  return options;
}

ScenarioProgramResult Solve(const ScenarioProgram& program, SolverChoice solver) {
  NlpBackend backend;
  ScenarioProgramResult result;
  const Status status = SolveScenarioProgram(program, Options(solver), &backend, &result);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return result;
}

void ExpectBackendsAgree(const ScenarioProgram& program) {
  const ScenarioProgramResult sqp = Solve(program, SolverChoice::kSqp);
  const ScenarioProgramResult ipopt = Solve(program, SolverChoice::kIpopt);
  ASSERT_EQ(sqp.status, SolveStatus::kOptimal) << sqp.backend_status << " kkt " << sqp.kkt_residual;
  ASSERT_EQ(ipopt.status, SolveStatus::kOptimal) << ipopt.backend_status;
  EXPECT_EQ(sqp.solver, "sqp");
  EXPECT_EQ(ipopt.solver, "ipopt");
  EXPECT_NEAR(sqp.objective, ipopt.objective, kAgreement * std::max(1.0, std::abs(ipopt.objective)));
  EXPECT_NEAR((sqp.x - ipopt.x).cwiseAbs().maxCoeff(), 0, kAgreement) << "sqp " << sqp.x.transpose()
                                                                       << "\nipopt " << ipopt.x.transpose();
  for (const ProgramConstraintReport& report : sqp.constraints) EXPECT_TRUE(report.satisfied) << report.robust_value;
}

/// Draws the programs; every constraint is built to hold at a random point
/// x0 with a random slack in [0, 0.5], so every program is feasible.
class RandomPrograms {
 public:
  explicit RandomPrograms(unsigned seed) : rng_(seed) {}

  double Uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  Eigen::VectorXd Uniform(int n, double lo, double hi) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = Uniform(lo, hi);
    return v;
  }

  /// `robust_kind` is the method of both robust constraints (scenario, or
  /// gradient or kernel with epsilon 0.1).
  ScenarioProgram Feasible(RobustMethodKind robust_kind) {
    const int n = 2 + static_cast<int>(rng_() % 5);
    x0_ = Uniform(n, -2, 2);
    ScenarioProgram program(n);
    const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return Uniform(-1, 1); });
    const Eigen::MatrixXd H = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    // The unconstrained minimum is pulled away from x0 so constraints bind.
    EXPECT_TRUE(program.SetQuadraticObjective(H, Uniform(n, -10, 10), Uniform(-1, 1)).ok());
    Eigen::VectorXd lower = Eigen::VectorXd::Constant(n, -kInf), upper = Eigen::VectorXd::Constant(n, kInf);
    for (int i = 0; i < n; i += 2) {
      lower[i] = x0_[i] - Uniform(0, 1.5);
      upper[i] = x0_[i] + Uniform(0, 1.5);
    }
    EXPECT_TRUE(program.SetBounds(lower, upper).ok());
    for (int row = 0; row < 2; ++row) AddPlainRow(&program);
    // One equality through x0: a.x = a.x0.
    const Eigen::VectorXd a = Uniform(n, -1, 1);
    EXPECT_TRUE(program.AddPlainConstraint(*LinearConstraint::CreatePlain(a, a.dot(x0_)), {}, true).ok());
    RobustMethod method;
    method.kind = robust_kind;
    method.epsilon = robust_kind == RobustMethodKind::kScenario ? 0 : 0.1;
    AddRobustLinear(method, &program);
    AddRobustExpression(method, &program);
    return program;
  }

  /// a.x <= a.x0 + slack.
  void AddPlainRow(ScenarioProgram* program) {
    const Eigen::VectorXd a = Uniform(program->num_variables(), -1, 1);
    EXPECT_TRUE(program->AddPlainConstraint(*LinearConstraint::CreatePlain(a, a.dot(x0_) + Uniform(0, 0.5))).ok());
  }

  /// a.x + g.xi - b <= 0 over 10 scenarios of xi in R^2, with b set so that
  /// the counterpart's value at x0 is -slack (b enters it with slope -1).
  void AddRobustLinear(const RobustMethod& method, ScenarioProgram* program) {
    const int n = program->num_variables();
    const Eigen::VectorXd a = Uniform(n, -1, 1), g = Uniform(2, -1, 1);
    const Eigen::MatrixXd scenarios = Scenarios(10);
    const double at_x0 = RobustValue(*LinearConstraint::Create(a, g, 0), scenarios, method, x0_);
    auto counterpart = RobustCounterpart::Create(*LinearConstraint::Create(a, g, at_x0 + Uniform(0, 0.5)), scenarios,
                                                 method);
    ASSERT_TRUE(counterpart.ok()) << counterpart.status().ToString();
    ASSERT_TRUE(program->AddRobustConstraint(std::move(*counterpart)).ok());
  }

  /// p (x1 + xi1)^2 + q (x2 + xi2)^2 + r x1 - s x2 - B <= 0 on the first two
  /// variables (convex), B set the same way.
  void AddRobustExpression(const RobustMethod& method, ScenarioProgram* program) {
    char body[256];
    std::snprintf(body, sizeof body, "%.17g*(x1 + xi1)^2 + %.17g*(x2 + xi2)^2 + %.17g*x1 - %.17g*x2", Uniform(0.1, 1),
                  Uniform(0.1, 1), Uniform(-1, 1), Uniform(-1, 1));
    const Eigen::MatrixXd scenarios = Scenarios(8);
    const Eigen::Vector2d x = x0_.head(2);
    const double at_x0 = RobustValue(Expression(body), scenarios, method, x);
    char text[320];
    std::snprintf(text, sizeof text, "%s - %.17g", body, at_x0 + Uniform(0, 0.5));
    auto counterpart = RobustCounterpart::Create(Expression(text), scenarios, method);
    ASSERT_TRUE(counterpart.ok()) << counterpart.status().ToString();
    ASSERT_TRUE(program->AddRobustConstraint(std::move(*counterpart), {0, 1}).ok());
  }

  const Eigen::VectorXd& x0() const { return x0_; }

 private:
  static std::shared_ptr<const UncertainConstraint> Expression(const std::string& text) {
    auto built = ExpressionConstraint::Create(text, 2, 2);
    EXPECT_TRUE(built.ok()) << built.status().ToString() << " " << text;
    return std::move(*built);
  }

  Eigen::MatrixXd Scenarios(int count) {
    std::normal_distribution<double> normal(0, 0.3);
    return Eigen::MatrixXd::NullaryExpr(count, 2, [&] { return normal(rng_); });
  }

  static double RobustValue(std::shared_ptr<const UncertainConstraint> constraint, const Eigen::MatrixXd& scenarios,
                            const RobustMethod& method, const Eigen::VectorXd& x) {
    auto counterpart = RobustCounterpart::Create(std::move(constraint), scenarios, method);
    EXPECT_TRUE(counterpart.ok()) << counterpart.status().ToString();
    NlpBackend solver;
    StatusOr<RobustEvaluation> evaluation = counterpart->Evaluate(x, &solver);
    EXPECT_TRUE(evaluation.ok()) << evaluation.status().ToString();
    return evaluation->robust_value;
  }

  std::mt19937 rng_;
  Eigen::VectorXd x0_;
};

TEST(ScenarioProgramBackends, RandomFeasibleConvexProgramsAgree) {
  for (unsigned seed = 1; seed <= 30; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomPrograms programs(seed);
    ExpectBackendsAgree(programs.Feasible(seed % 2 ? RobustMethodKind::kScenario : RobustMethodKind::kGradient));
  }
}

// A random feasible program plus a.x <= a.x0 - 1 and a.x >= a.x0: no point
// meets both. The SQP says so; Ipopt at least does not claim an optimum.
// The same programs with the kernel method (epsilon 0.1) on both robust
// constraints; few, since each kernel solve takes ~0.1 s on Ipopt (40 seeds
// agreed when this was written, in 11 s).
TEST(ScenarioProgramBackends, RandomKernelProgramsAgree) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomPrograms programs(seed);
    ExpectBackendsAgree(programs.Feasible(RobustMethodKind::kKernel));
  }
}

TEST(ScenarioProgramBackends, InfeasibleProgramsAreInfeasibleOnTheSqp) {
  for (unsigned seed = 101; seed <= 105; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomPrograms programs(seed);
    ScenarioProgram program = programs.Feasible(RobustMethodKind::kScenario);
    const Eigen::VectorXd a = programs.Uniform(program.num_variables(), -1, 1);
    const double at_x0 = a.dot(programs.x0());
    ASSERT_TRUE(program.AddPlainConstraint(*LinearConstraint::CreatePlain(a, at_x0 - 1)).ok());
    ASSERT_TRUE(program.AddPlainConstraint(*LinearConstraint::CreatePlain(-a, -at_x0)).ok());
    const ScenarioProgramResult sqp = Solve(program, SolverChoice::kSqp);
    const ScenarioProgramResult ipopt = Solve(program, SolverChoice::kIpopt);
    EXPECT_EQ(sqp.status, SolveStatus::kInfeasible) << SolveStatusName(sqp.status) << " " << sqp.backend_status;
    EXPECT_NE(ipopt.status, SolveStatus::kOptimal) << ipopt.backend_status;
  }
}

/// `program` with its rows added again: the inequalities (plain and
/// robust), and the equality too when `equalities`.
void DuplicateRows(bool equalities, ScenarioProgram* program) {
  const std::vector<ProgramConstraint> rows = program->constraints();
  for (const ProgramConstraint& row : rows) {
    if (row.robust) {
      ASSERT_TRUE(program->AddRobustConstraint(row.robust, row.variables).ok());
    } else if (!row.equality || equalities) {
      ASSERT_TRUE(program->AddPlainConstraint(row.plain, row.variables, row.equality).ok());
    }
  }
}

// Every inequality of a random program twice (plain and robust): the
// duplicates' multipliers are not unique, the optimum is.
TEST(ScenarioProgramBackends, DuplicateInequalityRowsConverge) {
  for (unsigned seed = 201; seed <= 205; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomPrograms programs(seed);
    ScenarioProgram program = programs.Feasible(RobustMethodKind::kScenario);
    DuplicateRows(false, &program);
    ExpectBackendsAgree(program);
  }
}

// Every row twice, the equality too (a rank-deficient equality Jacobian):
// the SQP keeps the optimum of the program without duplicates, solved by
// Ipopt. Ipopt itself is not asked on the duplicated equality: there it can
// report "optimal" away from the optimum (seed 203: objective 6.2854 after
// 1 iteration with kkt_residual 2e-16, against 5.4794; the equality alone
// doubled: 5.5029; seed 205 "Solved_To_Acceptable_Level" at 21.6594959460,
// 1e-9 below the optimum). Ipopt's log of seed 203: unscaled dual
// infeasibility 0.29 at exit, but "Overall NLP error" (scaled) 2.2e-16, the
// equality pair's multipliers -92.4 and +85.1: the s_d scaling by the
// multipliers' size hides the stationarity error, and kkt_residual (the
// scaled error) says 2e-16.
TEST(ScenarioProgramBackends, DuplicateEqualityKeepsTheOptimumOnTheSqp) {
  for (unsigned seed = 201; seed <= 205; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const ScenarioProgram single = RandomPrograms(seed).Feasible(RobustMethodKind::kScenario);
    ScenarioProgram doubled = RandomPrograms(seed).Feasible(RobustMethodKind::kScenario);
    DuplicateRows(true, &doubled);
    const ScenarioProgramResult sqp = Solve(doubled, SolverChoice::kSqp);
    const ScenarioProgramResult ipopt = Solve(single, SolverChoice::kIpopt);
    ASSERT_EQ(sqp.status, SolveStatus::kOptimal) << sqp.backend_status;
    ASSERT_EQ(ipopt.status, SolveStatus::kOptimal) << ipopt.backend_status;
    EXPECT_NEAR(sqp.objective, ipopt.objective, kAgreement * std::max(1.0, std::abs(ipopt.objective)));
    EXPECT_NEAR((sqp.x - ipopt.x).cwiseAbs().maxCoeff(), 0, kAgreement);
  }
}

// A linear objective (zero Hessian) over a box with a robust linear row: an
// LP whose optimum is a vertex, unique for these random costs.
TEST(ScenarioProgramBackends, ZeroHessianConverges) {
  for (unsigned seed = 301; seed <= 305; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomPrograms programs(seed);
    const int n = 3;
    ScenarioProgram program(n);
    ASSERT_TRUE(program.SetQuadraticObjective(Eigen::MatrixXd::Zero(n, n), programs.Uniform(n, -1, 1), 0).ok());
    ASSERT_TRUE(program.SetBounds(Eigen::VectorXd::Constant(n, -3), Eigen::VectorXd::Constant(n, 3)).ok());
    auto row = LinearConstraint::Create(Eigen::Vector3d(1, 1, 1), Eigen::Vector2d(1, -1), 1);
    ASSERT_TRUE(row.ok());
    auto counterpart = RobustCounterpart::Create(std::move(*row), (Eigen::MatrixXd(3, 2) << 0.1, 0.2, -0.3, 0.1,
                                                                   0.2, -0.2).finished(), RobustMethod{});
    ASSERT_TRUE(counterpart.ok());
    ASSERT_TRUE(program.AddRobustConstraint(std::move(*counterpart)).ok());
    ExpectBackendsAgree(program);
  }
}

// The initial guess sits on the lower bound x1 >= 0 that is active at the
// optimum (the unconstrained minimum has x1 = -1), with a robust row active
// too: min (x1 + 1)^2 + (x2 - 1)^2 + (x3 - 2)^2, x2 + x3 + xi <= 1.
TEST(ScenarioProgramBackends, BoundActiveAtTheStartConverges) {
  ScenarioProgram program(3);
  ASSERT_TRUE(program.SetQuadraticObjective(2 * Eigen::Matrix3d::Identity(), Eigen::Vector3d(2, -2, -4), 6).ok());
  ASSERT_TRUE(program.SetBounds(Eigen::Vector3d(0, -kInf, -kInf), Eigen::Vector3d(kInf, kInf, kInf)).ok());
  ASSERT_TRUE(program.SetInitialGuess(Eigen::Vector3d(0, 0, 0)).ok());
  auto row = LinearConstraint::Create(Eigen::Vector3d(0, 1, 1), Eigen::VectorXd::Ones(1), 1);
  ASSERT_TRUE(row.ok());
  auto counterpart =
      RobustCounterpart::Create(std::move(*row), (Eigen::MatrixXd(2, 1) << 0.1, 0.3).finished(), RobustMethod{});
  ASSERT_TRUE(counterpart.ok());
  ASSERT_TRUE(program.AddRobustConstraint(std::move(*counterpart)).ok());
  ExpectBackendsAgree(program);
  // By hand: x1 = 0; x2 + x3 <= 0.7 binds, projecting (1, 2) onto it gives
  // (1 - 1.15, 2 - 1.15).
  const ScenarioProgramResult sqp = Solve(program, SolverChoice::kSqp);
  EXPECT_NEAR(sqp.x[0], 0, 1e-8);
  EXPECT_NEAR(sqp.x[1], -0.15, 1e-7);
  EXPECT_NEAR(sqp.x[2], 0.85, 1e-7);
}

}  // namespace
}  // namespace drc
