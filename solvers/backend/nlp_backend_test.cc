#include "solvers/backend/nlp_backend.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace drc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// minimize (w1 - 2)^2 + (w2 - 2)^2  subject to  w1^2 + w2^2 <= 1, from
/// (2, 2): the minimum is (1, 1)/sqrt(2), objective 2 (2 - 1/sqrt(2))^2.
class DiskProgram : public NonlinearProgram {
 public:
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 1; }
  void Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
              Eigen::VectorXd* g_upper) const override {
    *w_lower = Eigen::Vector2d(-kInf, -kInf);
    *w_upper = Eigen::Vector2d(kInf, kInf);
    *g_lower = Eigen::VectorXd::Constant(1, -kInf);
    *g_upper = Eigen::VectorXd::Constant(1, 1);
  }
  Eigen::VectorXd InitialGuess() const override { return Eigen::Vector2d(2, 2); }
  std::vector<SparseEntry> JacobianStructure() const override { return {{0, 0}, {0, 1}}; }
  std::vector<SparseEntry> HessianStructure() const override { return {{0, 0}, {1, 1}}; }
  bool Objective(const Eigen::VectorXd& w, double* value) const override {
    *value = (w[0] - 2) * (w[0] - 2) + (w[1] - 2) * (w[1] - 2);
    return true;
  }
  bool ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* gradient) const override {
    *gradient = 2 * (w - Eigen::Vector2d(2, 2));
    return true;
  }
  bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const override {
    *values = Eigen::VectorXd::Constant(1, w.squaredNorm());
    return true;
  }
  bool JacobianValues(const Eigen::VectorXd& w, double* values) const override {
    values[0] = 2 * w[0];
    values[1] = 2 * w[1];
    return true;
  }
  bool HessianValues(const Eigen::VectorXd&, double objective_factor, const Eigen::VectorXd& multipliers,
                     double* values) const override {
    values[0] = values[1] = 2 * objective_factor + 2 * multipliers[0];
    return true;
  }
};

/// minimize exp(w1) + exp(w2)  subject to  w1 + w2 >= 1, from the feasible
/// (2, 1): the minimum is (0.5, 0.5), objective 2 exp(0.5). The constraint
/// is linear, so every iterate of either backend stays feasible; the
/// objective is not quadratic, so one iteration does not converge.
class ExpProgram : public NonlinearProgram {
 public:
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 1; }
  void Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
              Eigen::VectorXd* g_upper) const override {
    *w_lower = Eigen::Vector2d(-kInf, -kInf);
    *w_upper = Eigen::Vector2d(kInf, kInf);
    *g_lower = Eigen::VectorXd::Constant(1, 1);
    *g_upper = Eigen::VectorXd::Constant(1, kInf);
  }
  Eigen::VectorXd InitialGuess() const override { return Eigen::Vector2d(2, 1); }
  std::vector<SparseEntry> JacobianStructure() const override { return {{0, 0}, {0, 1}}; }
  std::vector<SparseEntry> HessianStructure() const override { return {{0, 0}, {1, 1}}; }
  bool Objective(const Eigen::VectorXd& w, double* value) const override {
    *value = std::exp(w[0]) + std::exp(w[1]);
    return true;
  }
  bool ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* gradient) const override {
    *gradient = Eigen::Vector2d(std::exp(w[0]), std::exp(w[1]));
    return true;
  }
  bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const override {
    *values = Eigen::VectorXd::Constant(1, w[0] + w[1]);
    return true;
  }
  bool JacobianValues(const Eigen::VectorXd&, double* values) const override {
    values[0] = values[1] = 1;
    return true;
  }
  bool HessianValues(const Eigen::VectorXd& w, double objective_factor, const Eigen::VectorXd&,
                     double* values) const override {
    values[0] = objective_factor * std::exp(w[0]);
    values[1] = objective_factor * std::exp(w[1]);
    return true;
  }
};

const double kDiskCorner = 1 / std::sqrt(2.0);

NlpSolution SolveOrDie(const NonlinearProgram& program, const SolverOptions& options,
                       const NlpWarmStart* warm_start = nullptr) {
  NlpBackend backend;
  NlpSolution solution;
  const Status status = backend.Solve(program, options, warm_start, &solution);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return solution;
}

TEST(SolverChoice, NamesRoundTripAndBadNamesFail) {
  for (SolverChoice choice : {SolverChoice::kAuto, SolverChoice::kSqp, SolverChoice::kIpopt}) {
    StatusOr<SolverChoice> parsed = ParseSolverChoice(SolverChoiceName(choice));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, choice);
  }
  EXPECT_STREQ(SolverChoiceName(SolverChoice::kAuto), "auto");
  EXPECT_STREQ(SolverChoiceName(SolverChoice::kSqp), "sqp");
  EXPECT_STREQ(SolverChoiceName(SolverChoice::kIpopt), "ipopt");
  for (const char* bad : {"", "SQP", "osqp", "auto "}) {
    StatusOr<SolverChoice> parsed = ParseSolverChoice(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(parsed.status().field(), "");
  }
}

TEST(SolverOptions, ValidateNamesTheField) {
  EXPECT_TRUE(SolverOptions{}.Validate().ok());
  const auto message = [](auto change) {
    SolverOptions options;
    change(options);
    const Status status = options.Validate();
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(status.field(), "");
    return status.message();
  };
  EXPECT_EQ(message([](SolverOptions& o) { o.tolerance = 0; }), "tolerance must be a positive number");
  EXPECT_EQ(message([](SolverOptions& o) { o.tolerance = kInf; }), "tolerance must be a positive number");
  EXPECT_EQ(message([](SolverOptions& o) { o.max_iterations = -1; }), "max_iterations must not be negative");
  EXPECT_EQ(message([](SolverOptions& o) { o.time_limit_s = 0; }), "time_limit_s must be positive");
  EXPECT_EQ(message([](SolverOptions& o) { o.time_limit_s = std::nan(""); }), "time_limit_s must be positive");
  EXPECT_EQ(message([](SolverOptions& o) { o.print_level = 13; }), "print_level must be between 0 and 12");
  EXPECT_EQ(message([](SolverOptions& o) { o.real_time_iterations = -1; }),
            "real_time_iterations must be between 0 and 100");
  EXPECT_EQ(message([](SolverOptions& o) { o.real_time_iterations = 101; }),
            "real_time_iterations must be between 0 and 100");
  SolverOptions edge;
  edge.real_time_iterations = 100;
  edge.max_iterations = 0;
  edge.print_level = 12;
  EXPECT_TRUE(edge.Validate().ok());
}

TEST(SolverOptions, EachBackendGetsItsShare) {
  SolverOptions options;
  options.tolerance = 1e-6;
  options.max_iterations = 3000;
  options.time_limit_s = 2.5;
  options.print_level = 4;
  options.real_time_iterations = 7;
  const IpoptOptions ipopt = options.ForIpopt();
  EXPECT_EQ(ipopt.tolerance, 1e-6);
  EXPECT_EQ(ipopt.max_iterations, 3000);
  EXPECT_EQ(ipopt.time_limit_s, 2.5);
  EXPECT_EQ(ipopt.print_level, 4);
  EXPECT_FALSE(ipopt.adaptive_barrier);
  EXPECT_EQ(ipopt.bound_relax_factor, 0);
  const SqpOptions sqp = options.ForSqp();
  EXPECT_EQ(sqp.tolerance, 1e-6);
  EXPECT_EQ(sqp.max_iterations, 200);  // capped
  EXPECT_EQ(sqp.time_limit_s, 2.5);
  EXPECT_EQ(sqp.print_level, 4);
  EXPECT_EQ(sqp.real_time_iterations, 7);
  options.max_iterations = 35;
  EXPECT_EQ(options.ForSqp().max_iterations, 35);
}

TEST(NlpBackend, RealTimeAnswerNeedsTheModeTheLimitAndFeasibility) {
  SolverOptions options;
  options.real_time_iterations = 2;
  NlpSolution solution;
  solution.status = SolveStatus::kIterationLimit;
  solution.constraint_violation = 1e-6;
  EXPECT_TRUE(IsRealTimeAnswer(options, solution));
  solution.constraint_violation = 1.1e-6;
  EXPECT_FALSE(IsRealTimeAnswer(options, solution));
  solution.constraint_violation = 0;
  solution.status = SolveStatus::kTimeLimit;
  EXPECT_FALSE(IsRealTimeAnswer(options, solution));
  solution.status = SolveStatus::kOptimal;  // optimal is an answer of its own, not a real-time one
  EXPECT_FALSE(IsRealTimeAnswer(options, solution));
  solution.status = SolveStatus::kIterationLimit;
  options.real_time_iterations = 0;
  EXPECT_FALSE(IsRealTimeAnswer(options, solution));
}

TEST(NlpBackend, EachChoiceSolvesAndSaysWho) {
  const DiskProgram program;
  const double objective = 2 * (2 - kDiskCorner) * (2 - kDiskCorner);
  for (auto [choice, who] : {std::pair{SolverChoice::kIpopt, "ipopt"}, std::pair{SolverChoice::kSqp, "sqp"},
                             std::pair{SolverChoice::kAuto, "sqp"}}) {
    SolverOptions options;
    options.solver = choice;
    const NlpSolution solution = SolveOrDie(program, options);
    EXPECT_EQ(solution.status, SolveStatus::kOptimal) << who;
    EXPECT_EQ(solution.solver, who);
    EXPECT_NEAR(solution.w[0], kDiskCorner, 1e-7) << who;
    EXPECT_NEAR(solution.w[1], kDiskCorner, 1e-7) << who;
    EXPECT_NEAR(solution.objective, objective, 1e-7) << who;
    EXPECT_LE(solution.kkt_residual, options.tolerance) << who;
    EXPECT_GT(solution.iterations, 0) << who;
  }
}

TEST(NlpBackend, AutoFallsBackToIpoptWhenTheSqpDoesNotFinish) {
  // One SQP iteration from (2, 2) leaves the disk constraint violated (the
  // linearization is not the circle), so it is no real-time answer: Ipopt
  // solves again from the same start and answers.
  const DiskProgram program;
  SolverOptions options;
  options.real_time_iterations = 1;
  const auto before = std::chrono::steady_clock::now();
  const NlpSolution solution = SolveOrDie(program, options);
  const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - before).count();
  EXPECT_EQ(solution.solver, "ipopt");
  EXPECT_EQ(solution.status, SolveStatus::kOptimal);
  EXPECT_NEAR(solution.w[0], kDiskCorner, 1e-7);
  EXPECT_GT(solution.solve_time_ms, 0);
  EXPECT_LE(solution.solve_time_ms, wall_ms);
  // The SQP alone keeps its unfinished answer.
  options.solver = SolverChoice::kSqp;
  const NlpSolution alone = SolveOrDie(program, options);
  EXPECT_EQ(alone.solver, "sqp");
  EXPECT_NE(alone.status, SolveStatus::kOptimal);
  EXPECT_LE(alone.iterations, 1);
  EXPECT_GT(alone.constraint_violation, 1e-6);
}

TEST(NlpBackend, AutoKeepsAFeasibleRealTimeIterate) {
  const ExpProgram program;
  SolverOptions options;
  options.real_time_iterations = 1;
  const NlpSolution solution = SolveOrDie(program, options);
  EXPECT_EQ(solution.solver, "sqp");
  EXPECT_EQ(solution.status, SolveStatus::kIterationLimit);
  EXPECT_EQ(solution.iterations, 1);
  EXPECT_LE(solution.constraint_violation, 1e-6);
  EXPECT_GE(solution.w[0] + solution.w[1], 1 - 1e-6);
  EXPECT_GT(solution.kkt_residual, options.tolerance);
  // Without real-time mode the same iteration limit is a failure Ipopt retries
  // (and, with the same single iteration, does not finish either).
  options.real_time_iterations = 0;
  options.max_iterations = 1;
  const NlpSolution limited = SolveOrDie(program, options);
  EXPECT_EQ(limited.solver, "ipopt");
  EXPECT_EQ(limited.status, SolveStatus::kIterationLimit);
  // Ipopt ignores real_time_iterations.
  options.solver = SolverChoice::kIpopt;
  options.max_iterations = 3000;
  options.real_time_iterations = 1;
  const NlpSolution ipopt = SolveOrDie(program, options);
  EXPECT_EQ(ipopt.solver, "ipopt");
  EXPECT_EQ(ipopt.status, SolveStatus::kOptimal);
  EXPECT_NEAR(ipopt.w[0], 0.5, 1e-7);
  EXPECT_NEAR(ipopt.objective, 2 * std::exp(0.5), 1e-7);
}

TEST(NlpBackend, NoTimeLeftKeepsTheSqpAnswer) {
  const DiskProgram program;
  SolverOptions options;
  options.time_limit_s = 1e-9;
  const NlpSolution solution = SolveOrDie(program, options);
  EXPECT_EQ(solution.solver, "sqp");
  EXPECT_EQ(solution.status, SolveStatus::kTimeLimit);
}

TEST(NlpBackend, WarmStartFromTheSolutionFinishesQuickly) {
  const ExpProgram program;
  for (SolverChoice choice : {SolverChoice::kIpopt, SolverChoice::kAuto}) {
    SolverOptions options;
    options.solver = choice;
    NlpBackend backend;
    NlpSolution cold, warm;
    ASSERT_TRUE(backend.Solve(program, options, nullptr, &cold).ok());
    ASSERT_EQ(cold.status, SolveStatus::kOptimal);
    const NlpWarmStart start = cold.AsWarmStart();
    ASSERT_TRUE(backend.Solve(program, options, &start, &warm).ok());
    EXPECT_EQ(warm.status, SolveStatus::kOptimal);
    EXPECT_NEAR(warm.w[1], 0.5, 1e-7);
    EXPECT_LE(warm.iterations, cold.iterations);
  }
}

TEST(NlpBackend, BadOptionsFailAtOptions) {
  const DiskProgram program;
  SolverOptions options;
  options.real_time_iterations = 101;
  NlpBackend backend;
  NlpSolution solution;
  const Status status = backend.Solve(program, options, nullptr, &solution);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "/options");
  EXPECT_EQ(status.message(), "real_time_iterations must be between 0 and 100");
}

}  // namespace
}  // namespace drc
