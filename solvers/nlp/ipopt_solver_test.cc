#include "solvers/nlp/ipopt_solver.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// minimize sum_i (w_i - target_i)^2 subject to g_lower <= A w <= g_upper and
// w_lower <= w <= w_upper: a convex program whose optimum is known in closed
// form for the cases below. With `evaluation_delay` each objective
// evaluation sleeps, so that a solve takes wall-clock time but no CPU time.
class SeparableQuadratic : public NonlinearProgram {
 public:
  SeparableQuadratic(Eigen::VectorXd target, Eigen::MatrixXd rows, Eigen::VectorXd g_lower,
                     Eigen::VectorXd g_upper)
      : target_(std::move(target)),
        rows_(std::move(rows)),
        g_lower_(std::move(g_lower)),
        g_upper_(std::move(g_upper)),
        w_lower_(Eigen::VectorXd::Constant(target_.size(), -kInfinity)),
        w_upper_(Eigen::VectorXd::Constant(target_.size(), kInfinity)),
        initial_(Eigen::VectorXd::Zero(target_.size())) {}

  void SetVariableBounds(Eigen::VectorXd lower, Eigen::VectorXd upper) {
    w_lower_ = std::move(lower);
    w_upper_ = std::move(upper);
  }
  void SetInitialGuess(Eigen::VectorXd initial) { initial_ = std::move(initial); }
  void SetEvaluationDelay(std::chrono::milliseconds delay) { evaluation_delay_ = delay; }

  int num_variables() const override { return static_cast<int>(target_.size()); }
  int num_constraints() const override { return static_cast<int>(rows_.rows()); }
  void Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
              Eigen::VectorXd* g_upper) const override {
    *w_lower = w_lower_;
    *w_upper = w_upper_;
    *g_lower = g_lower_;
    *g_upper = g_upper_;
  }
  Eigen::VectorXd InitialGuess() const override { return initial_; }
  std::vector<SparseEntry> JacobianStructure() const override {
    std::vector<SparseEntry> entries;
    for (int i = 0; i < rows_.rows(); ++i) {
      for (int j = 0; j < rows_.cols(); ++j) entries.push_back({i, j});
    }
    return entries;
  }
  std::vector<SparseEntry> HessianStructure() const override {
    std::vector<SparseEntry> entries;
    for (int i = 0; i < target_.size(); ++i) entries.push_back({i, i});
    return entries;
  }
  bool Objective(const Eigen::VectorXd& w, double* value) const override {
    if (evaluation_delay_.count() > 0) std::this_thread::sleep_for(evaluation_delay_);
    *value = (w - target_).squaredNorm();
    return true;
  }
  bool ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* gradient) const override {
    *gradient = 2 * (w - target_);
    return true;
  }
  bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const override {
    *values = rows_ * w;
    return true;
  }
  bool JacobianValues(const Eigen::VectorXd&, double* values) const override {
    for (int i = 0; i < rows_.rows(); ++i) {
      for (int j = 0; j < rows_.cols(); ++j) *values++ = rows_(i, j);
    }
    return true;
  }
  bool HessianValues(const Eigen::VectorXd&, double objective_factor, const Eigen::VectorXd&,
                     double* values) const override {
    for (int i = 0; i < target_.size(); ++i) values[i] = 2 * objective_factor;
    return true;
  }

 private:
  Eigen::VectorXd target_;
  Eigen::MatrixXd rows_;
  Eigen::VectorXd g_lower_, g_upper_, w_lower_, w_upper_, initial_;
  std::chrono::milliseconds evaluation_delay_{0};
};

// min (x - 1)^2 + (y - 2)^2 s.t. x + y <= 1: the projection of (1, 2) onto
// the half plane, (0, 1), with objective 2 and multiplier 2.
SeparableQuadratic HalfPlaneProjection() {
  return SeparableQuadratic(Eigen::Vector2d(1, 2), Eigen::RowVector2d(1, 1), Eigen::VectorXd::Constant(1, -kInfinity),
                            Eigen::VectorXd::Constant(1, 1));
}

NlpSolution MustSolve(IpoptSolver& solver, const NonlinearProgram& program, const IpoptOptions& options = {},
                      const NlpWarmStart* warm_start = nullptr) {
  NlpSolution solution;
  const Status status = solver.Solve(program, options, warm_start, &solution);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return solution;
}

TEST(IpoptSolver, ProjectionOntoAHalfPlane) {
  IpoptSolver solver;
  const NlpSolution solution = MustSolve(solver, HalfPlaneProjection());
  EXPECT_EQ(solution.status, SolveStatus::kOptimal);
  EXPECT_EQ(solution.backend_status, "Solve_Succeeded");
  ASSERT_EQ(solution.w.size(), 2);
  EXPECT_NEAR(solution.w[0], 0, 1e-7);
  EXPECT_NEAR(solution.w[1], 1, 1e-7);
  EXPECT_NEAR(solution.objective, 2, 1e-7);
  ASSERT_EQ(solution.constraint_values.size(), 1);
  EXPECT_NEAR(solution.constraint_values[0], 1, 1e-7);
  // Ipopt's sign convention: lambda >= 0 at an active upper bound.
  ASSERT_EQ(solution.constraint_multipliers.size(), 1);
  EXPECT_NEAR(solution.constraint_multipliers[0], 2, 1e-6);
  EXPECT_LE(solution.constraint_violation, 1e-8);
  EXPECT_GT(solution.iterations, 0);
  EXPECT_GE(solution.solve_time_ms, 0);
  EXPECT_TRUE(solution.log.empty());
}

TEST(IpoptSolver, BoundsOnly) {
  // min (x - 3)^2 + (y + 1)^2 over [0, 2]^2: the corner (2, 0), where the
  // upper bound of x and the lower bound of y are active with multiplier 2.
  SeparableQuadratic program(Eigen::Vector2d(3, -1), Eigen::MatrixXd(0, 2), Eigen::VectorXd(0),
                             Eigen::VectorXd(0));
  program.SetVariableBounds(Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 2));
  program.SetInitialGuess(Eigen::Vector2d(1, 1));
  IpoptSolver solver;
  const NlpSolution solution = MustSolve(solver, program);
  EXPECT_EQ(solution.status, SolveStatus::kOptimal);
  EXPECT_NEAR(solution.w[0], 2, 1e-7);
  EXPECT_NEAR(solution.w[1], 0, 1e-7);
  EXPECT_NEAR(solution.objective, 2, 1e-7);
  EXPECT_EQ(solution.constraint_values.size(), 0);
  // bound_relax_factor 0: the bounds hold exactly.
  EXPECT_LE(solution.w[0], 2);
  EXPECT_GE(solution.w[1], 0);
  EXPECT_NEAR(solution.bound_upper_multipliers[0], 2, 1e-6);
  EXPECT_NEAR(solution.bound_lower_multipliers[1], 2, 1e-6);
  EXPECT_NEAR(solution.bound_lower_multipliers[0], 0, 1e-6);
  EXPECT_NEAR(solution.bound_upper_multipliers[1], 0, 1e-6);
}

TEST(IpoptSolver, InfeasibleIsASolveStatusNotAFailedCall) {
  // x + y <= 1 and x + y >= 3 admit no point.
  Eigen::MatrixXd rows(2, 2);
  rows << 1, 1, 1, 1;
  const SeparableQuadratic program(Eigen::Vector2d(1, 2), rows, Eigen::Vector2d(-kInfinity, 3),
                                   Eigen::Vector2d(1, kInfinity));
  IpoptSolver solver;
  const NlpSolution solution = MustSolve(solver, program);
  EXPECT_EQ(solution.status, SolveStatus::kInfeasible) << solution.backend_status;
  EXPECT_GT(solution.constraint_violation, 0.5);
  EXPECT_EQ(solution.w.size(), 2);
}

TEST(IpoptSolver, IterationLimit) {
  IpoptOptions options;
  options.max_iterations = 1;
  IpoptSolver solver;
  const NlpSolution solution = MustSolve(solver, HalfPlaneProjection(), options);
  EXPECT_EQ(solution.status, SolveStatus::kIterationLimit);
  EXPECT_EQ(solution.backend_status, "Maximum_Iterations_Exceeded");
  EXPECT_EQ(solution.iterations, 1);
}

TEST(IpoptSolver, WallClockDeadlineGivesTimeLimit) {
  // Each objective evaluation sleeps 30 ms, which uses no CPU time: only the
  // wall-clock deadline, checked every iteration, can end this solve early.
  SeparableQuadratic program = HalfPlaneProjection();
  program.SetEvaluationDelay(std::chrono::milliseconds(30));
  IpoptOptions options;
  options.time_limit_s = 0.01;
  IpoptSolver solver;
  const NlpSolution solution = MustSolve(solver, program, options);
  EXPECT_EQ(solution.status, SolveStatus::kTimeLimit) << solution.backend_status;
  EXPECT_EQ(solution.backend_status, "User_Requested_Stop");
  EXPECT_EQ(solution.iterations, 0);
  EXPECT_LT(solution.solve_time_ms, 1000);
  EXPECT_EQ(solution.w.size(), 2);
}

TEST(IpoptSolver, WarmStartTakesFewerIterations) {
  IpoptSolver solver;
  const SeparableQuadratic program = HalfPlaneProjection();
  const NlpSolution cold = MustSolve(solver, program);
  ASSERT_EQ(cold.status, SolveStatus::kOptimal);
  const NlpWarmStart warm_start = cold.AsWarmStart();
  EXPECT_EQ(warm_start.w, cold.w);
  EXPECT_EQ(warm_start.constraint_multipliers, cold.constraint_multipliers);
  const NlpSolution warm = MustSolve(solver, program, {}, &warm_start);
  EXPECT_EQ(warm.status, SolveStatus::kOptimal);
  EXPECT_LT(warm.iterations, cold.iterations);
  EXPECT_NEAR(warm.w[0], 0, 1e-7);
  EXPECT_NEAR(warm.w[1], 1, 1e-7);

  // A warm start of the wrong shape is the caller's bug, not the problem's.
  NlpWarmStart mismatched = warm_start;
  mismatched.constraint_multipliers = Eigen::VectorXd::Zero(2);
  NlpSolution solution;
  const Status status = solver.Solve(program, {}, &mismatched, &solution);
  EXPECT_EQ(status.code(), StatusCode::kInternal);
  EXPECT_EQ(status.message(), "warm start does not match the program's sizes");
}

TEST(IpoptSolver, PrintLevelFillsTheLog) {
  IpoptOptions options;
  options.print_level = 5;
  IpoptSolver solver;
  const NlpSolution solution = MustSolve(solver, HalfPlaneProjection(), options);
  EXPECT_EQ(solution.status, SolveStatus::kOptimal);
  EXPECT_NE(solution.log.find("EXIT: Optimal Solution Found"), std::string::npos) << solution.log;
  // The next quiet solve on the same solver does not keep the old log.
  EXPECT_TRUE(MustSolve(solver, HalfPlaneProjection()).log.empty());
}

TEST(IpoptOptions, DefaultsAreValid) { EXPECT_TRUE(IpoptOptions{}.Validate().ok()); }

TEST(IpoptOptions, ValidateNamesTheBadField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const struct {
    IpoptOptions options;
    std::string message;
  } cases[] = {
      {{.tolerance = 0}, "tolerance must be a positive number"},
      {{.tolerance = nan}, "tolerance must be a positive number"},
      {{.tolerance = kInfinity}, "tolerance must be a positive number"},
      {{.max_iterations = -1}, "max_iterations must not be negative"},
      {{.time_limit_s = 0}, "time_limit_s must be positive"},
      {{.time_limit_s = kInfinity}, "time_limit_s must be positive"},
      {{.print_level = -1}, "print_level must be between 0 and 12"},
      {{.print_level = 13}, "print_level must be between 0 and 12"},
      {{.bound_relax_factor = -1e-8}, "bound_relax_factor must not be negative"},
      {{.bound_relax_factor = nan}, "bound_relax_factor must not be negative"},
  };
  IpoptSolver solver;
  const SeparableQuadratic program = HalfPlaneProjection();
  for (const auto& c : cases) {
    const Status valid = c.options.Validate();
    EXPECT_EQ(valid.code(), StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(valid.field(), "") << c.message;
    EXPECT_EQ(valid.message(), c.message);
    // Solve refuses them before Ipopt runs, at "/options".
    NlpSolution solution;
    solution.iterations = 7;
    const Status solved = solver.Solve(program, c.options, nullptr, &solution);
    EXPECT_EQ(solved.code(), StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(solved.field(), "/options") << c.message;
    EXPECT_EQ(solved.message(), c.message);
    EXPECT_EQ(solution.iterations, 7) << c.message;
  }
  // 0 iterations is a valid (if useless) limit.
  EXPECT_TRUE(IpoptOptions{.max_iterations = 0}.Validate().ok());
}

TEST(IpoptSolver, RefusesAProgramWithoutVariables) {
  const SeparableQuadratic empty(Eigen::VectorXd(0), Eigen::MatrixXd(0, 0), Eigen::VectorXd(0), Eigen::VectorXd(0));
  IpoptSolver solver;
  NlpSolution solution;
  const Status status = solver.Solve(empty, {}, nullptr, &solution);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "the program has no variables");
}

}  // namespace
}  // namespace drc
