// The closed-form and jet overrides of HessianInX / GradientInX against the
// nested-AutoDiff reference (AutoDiffHessianInX / AutoDiffGradientInX).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/svm_constraint.h"

namespace drc {
namespace {

// Entrywise agreement to 1e-12 relative to the larger of the entry and the
// largest entry of the reference (so that a small entry obtained by
// cancellation of O(1) terms is judged against their size, not its own).
// NaN must match NaN and an infinity the same infinity.
constexpr double kRelativeTolerance = 1e-12;

// Appends the parts in turn: GCC 12 warns falsely (-Wrestrict) on
// `"literal" + std::string`.
template <typename... Parts>
std::string Concatenate(const Parts&... parts) {
  std::string out;
  ((out += parts), ...);
  return out;
}

bool Close(double actual, double expected, double scale) {
  if (std::isnan(expected)) return std::isnan(actual);
  if (std::isinf(expected)) return actual == expected;
  if (!std::isfinite(actual)) return false;
  return std::abs(actual - expected) <= kRelativeTolerance * std::max(std::abs(expected), scale);
}

double LargestFinite(const Eigen::MatrixXd& values) {
  double largest = 0;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (std::isfinite(values.data()[i])) largest = std::max(largest, std::abs(values.data()[i]));
  }
  return largest;
}

bool AllFinite(const ConstraintHessianInX& result) {
  return std::isfinite(result.value) && result.grad_x.allFinite() && result.hess_x.allFinite();
}

// The value must be bitwise the reference's (both evaluate the same double
// operations), or NaN where it is NaN.
void ExpectSameValue(double actual, double expected, const std::string& context) {
  if (std::isnan(expected)) {
    EXPECT_TRUE(std::isnan(actual)) << context << ": value " << actual << ", reference NaN";
  } else {
    EXPECT_EQ(actual, expected) << context;
  }
}

void ExpectMatches(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected, const std::string& what,
                   const std::string& context) {
  ASSERT_EQ(actual.rows(), expected.rows()) << context << ": " << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << context << ": " << what;
  const double scale = LargestFinite(expected);
  for (Eigen::Index i = 0; i < expected.rows(); ++i) {
    for (Eigen::Index j = 0; j < expected.cols(); ++j) {
      EXPECT_TRUE(Close(actual(i, j), expected(i, j), scale))
          << context << ": " << what << "(" << i << ", " << j << ") = " << actual(i, j) << ", reference "
          << expected(i, j);
    }
  }
}

// Compares both overrides with the AutoDiff reference at (x, xi); returns
// whether the reference was finite throughout (to keep the random tests
// from passing on NaN alone).
bool CompareWithAutoDiff(const UncertainConstraint& constraint, const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                         const std::string& context) {
  const ConstraintHessianInX reference = AutoDiffHessianInX(constraint, x, xi);
  const ConstraintHessianInX fast = constraint.HessianInX(x, xi);
  ExpectSameValue(fast.value, reference.value, context);
  ExpectSameValue(fast.value, constraint.Eval(x, xi), Concatenate(context, " (double Eval)"));
  ExpectMatches(fast.grad_x, reference.grad_x, "gradient", context);
  ExpectMatches(fast.hess_x, reference.hess_x, "hessian", context);

  const ConstraintGradientInX reference_gradient = AutoDiffGradientInX(constraint, x, xi);
  const ConstraintGradientInX fast_gradient = constraint.GradientInX(x, xi);
  ExpectSameValue(fast_gradient.value, reference_gradient.value, Concatenate(context, " (GradientInX)"));
  ExpectMatches(fast_gradient.grad_x, reference_gradient.grad_x, "GradientInX gradient", context);
  return AllFinite(reference);
}

Eigen::VectorXd RandomVector(int size, double bound, std::mt19937_64& random) {
  std::uniform_real_distribution<double> uniform(-bound, bound);
  Eigen::VectorXd out(size);
  for (int i = 0; i < size; ++i) out[i] = uniform(random);
  return out;
}

std::unique_ptr<ExpressionConstraint> MakeExpression(const std::string& text, int num_decision, int num_uncertain,
                                                     const ExpressionLimits& limits = {}) {
  StatusOr<std::unique_ptr<ExpressionConstraint>> created =
      ExpressionConstraint::Create(text, num_decision, num_uncertain, limits);
  EXPECT_TRUE(created.ok()) << text << ": " << created.status().ToString();
  return created.ok() ? std::move(created).value() : nullptr;
}

// One form per operator and function of the language, with A and B standing
// for random operands. Besides the bare forms (whose domain errors must give
// NaN exactly where AutoDiff does) there are guarded ones (log(|A| + 0.5))
// that keep most random cases finite, and forms whose constant operand
// exercises the skipped derivative terms (2^A, A^3, min(A, 0.5)).
const std::vector<std::string>& Forms() {
  // clang-format off
  static const std::vector<std::string> kForms = {
      "(A + B)",          "(A - B)",           "(A * B)",          "(A / B)",
      "(A / (1.5 + B^2))", "-(A)",             "+(A)",             "(A)^(B)",
      "(abs(A) + 0.5)^(B)", "(A)^2",           "(A)^3",            "(A)^-2",
      "(A)^0",            "(A)^1",             "(abs(A) + 0.1)^0.5", "(abs(A) + 0.5)^-1.5",
      "pow(A, B)",        "pow(abs(A) + 0.5, B)", "pow(A, 2)",     "2^(A)",
      "pi^(A)",           "0.5^(B - A)",       "exp(A)",           "log(A)",
      "log(abs(A) + 0.5)", "sqrt(A)",          "sqrt(abs(A) + 0.25)", "abs(A)",
      "sin(A)",           "cos(A)",            "tan(A)",           "tanh(A)",
      "sinh(A)",          "cosh(A)",           "atan(A)",          "min(A, B)",
      "max(A, B)",        "min(A, 0.5)",       "max(-0.5, A)",     "(A * 3 / 2)",
  };
  // clang-format on
  return kForms;
}

class ExpressionGenerator {
 public:
  ExpressionGenerator(int num_decision, int num_uncertain, uint64_t seed)
      : num_decision_(num_decision), num_uncertain_(num_uncertain), random_(seed) {}

  // A random formula `depth` forms deep (leaves at depth 0).
  std::string Generate(int depth) {
    if (depth <= 0 || Uniform(4) == 0) return Leaf();
    return Fill(Forms()[Uniform(static_cast<int>(Forms().size()))], depth);
  }

  // `form` with its A and B replaced by random operands.
  std::string Fill(const std::string& form, int depth) {
    std::string out;
    for (const char c : form) {
      if (c == 'A' || c == 'B') {
        out += Concatenate("(", Generate(depth - 1), ")");
      } else {
        out += c;
      }
    }
    return out;
  }

 private:
  int Uniform(int count) { return std::uniform_int_distribution<int>(0, count - 1)(random_); }

  std::string Leaf() {
    static const std::array<const char*, 8> kLiterals = {"0.5", "2", "1.5e-1", "3", "pi", "0.75", "1e0", ".25"};
    const int choice = Uniform(10);
    if (choice < 5) return Concatenate("x", std::to_string(1 + Uniform(num_decision_)));
    if (choice < 7 && num_uncertain_ > 0) return Concatenate("xi", std::to_string(1 + Uniform(num_uncertain_)));
    return kLiterals[Uniform(static_cast<int>(kLiterals.size()))];
  }

  int num_decision_;
  int num_uncertain_;
  std::mt19937_64 random_;
};

TEST(FastDerivativesTest, RandomExpressionsMatchAutoDiff) {
  int cases = 0, finite = 0;
  for (int n = 1; n <= 6; ++n) {
    for (int m = 0; m <= 3; ++m) {
      ExpressionGenerator generator(n, m, 1000 * n + m);
      std::mt19937_64 random(77 * n + m);
      for (int e = 0; e < 40; ++e) {
        const std::string text = generator.Generate(1 + e % 5);
        const auto constraint = MakeExpression(text, n, m);
        ASSERT_NE(constraint, nullptr);
        for (int point = 0; point < 3; ++point) {
          const Eigen::VectorXd x = RandomVector(n, 1.5, random);
          const Eigen::VectorXd xi = RandomVector(m, 1.0, random);
          ++cases;
          finite += CompareWithAutoDiff(*constraint, x, xi,
                                        Concatenate("n=", std::to_string(n), " m=", std::to_string(m), " ", text));
        }
      }
    }
  }
  // Most random cases must be finite for the comparison to mean something.
  EXPECT_GT(finite, cases * 6 / 10) << finite << " of " << cases;
}

// Every form at least once per (n, m), so no function or operator relies on
// the random draw to be covered.
TEST(FastDerivativesTest, EveryFormMatchesAutoDiff) {
  int cases = 0, finite = 0;
  for (int n = 1; n <= 6; ++n) {
    for (int m = 0; m <= 3; ++m) {
      ExpressionGenerator generator(n, m, 5000 + 10 * n + m);
      std::mt19937_64 random(9 * n + m);
      for (const std::string& form : Forms()) {
        for (int trial = 0; trial < 2; ++trial) {
          const std::string text = generator.Fill(form, 2 + trial);
          const auto constraint = MakeExpression(text, n, m);
          ASSERT_NE(constraint, nullptr);
          const Eigen::VectorXd x = RandomVector(n, 1.5, random);
          const Eigen::VectorXd xi = RandomVector(m, 1.0, random);
          ++cases;
          finite += CompareWithAutoDiff(*constraint, x, xi,
                                        Concatenate("n=", std::to_string(n), " m=", std::to_string(m), " ", text));
        }
      }
    }
  }
  EXPECT_GT(finite, cases * 6 / 10) << finite << " of " << cases;
}

// Each function of a single variable plain, where its partials are easiest
// to read off a failure.
TEST(FastDerivativesTest, SingleFunctionsMatchAutoDiff) {
  const std::vector<std::string> texts = {
      "exp(x1)",  "log(x1)",  "sqrt(x1)", "abs(x1)",  "sin(x1)", "cos(x1)",     "tan(x1)",
      "tanh(x1)", "sinh(x1)", "cosh(x1)", "atan(x1)", "x1^2.5",  "x1^x2",       "pow(x2, x1)",
      "x1 / x2",  "x1 * x2",  "x1 - x2",  "x1 + x2",  "-x1",     "min(x1, x2)", "max(x1, x2)",
  };
  for (const std::string& text : texts) {
    const auto constraint = MakeExpression(text, 2, 0);
    ASSERT_NE(constraint, nullptr);
    for (const double x1 : {0.3, 1.7}) {
      const Eigen::Vector2d x(x1, 0.8);
      EXPECT_TRUE(CompareWithAutoDiff(*constraint, x, Eigen::VectorXd(), text));
    }
  }
}

TEST(FastDerivativesTest, BenchmarkExpressionMatchesAutoDiff) {
  const auto constraint = MakeExpression("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
  ASSERT_NE(constraint, nullptr);
  const Eigen::Vector2d x(1.5, -0.25), xi(0.3, 0.7);
  EXPECT_TRUE(CompareWithAutoDiff(*constraint, x, xi, "P-exp"));
  const ConstraintHessianInX result = constraint->HessianInX(x, xi);
  const double kernel = std::exp(0.1 * (x[0] + xi[0]));
  EXPECT_NEAR(result.grad_x[0], 0.1 * kernel, 1e-15);
  EXPECT_EQ(result.grad_x[1], -1.0);
  EXPECT_NEAR(result.hess_x(0, 0), 0.01 * kernel, 1e-16);
  EXPECT_EQ(result.hess_x(0, 1), 0.0);
  EXPECT_EQ(result.hess_x(1, 1), 0.0);
}

// Constants carry no derivatives: the result is a zero gradient and Hessian
// of the right size, also when min/max picks a constant at run time.
TEST(FastDerivativesTest, ConstantResultsHaveZeroDerivatives) {
  const std::vector<std::string> texts = {"3 * pi - 2", "min(x1, 0.5)", "exp(max(x2, 4)) + 1", "xi1 * 2",
                                          "max(x1, 5) / 2 - min(3, x3)^2"};
  for (const std::string& text : texts) {
    const auto constraint = MakeExpression(text, 3, 1);
    ASSERT_NE(constraint, nullptr);
    const Eigen::Vector3d x(1.0, -2.0, 3.5);
    const Eigen::VectorXd xi = Eigen::VectorXd::Constant(1, 0.5);
    CompareWithAutoDiff(*constraint, x, xi, text);
    const ConstraintHessianInX result = constraint->HessianInX(x, xi);
    EXPECT_EQ(result.grad_x, Eigen::VectorXd::Zero(3)) << text;
    EXPECT_EQ(result.hess_x, Eigen::MatrixXd::Zero(3, 3)) << text;
    EXPECT_EQ(constraint->GradientInX(x, xi).grad_x, Eigen::VectorXd::Zero(3)) << text;
  }
}

TEST(FastDerivativesTest, UnusedVariablesGetZeroRowsAndColumns) {
  const auto constraint = MakeExpression("sin(x3) * exp(x5) + xi2", 6, 2);
  ASSERT_NE(constraint, nullptr);
  std::mt19937_64 random(3);
  const Eigen::VectorXd x = RandomVector(6, 1.0, random), xi = RandomVector(2, 1.0, random);
  EXPECT_TRUE(CompareWithAutoDiff(*constraint, x, xi, "unused"));
  const ConstraintHessianInX result = constraint->HessianInX(x, xi);
  for (const int unused : {0, 1, 3, 5}) {
    EXPECT_EQ(result.grad_x[unused], 0.0);
    EXPECT_EQ(result.hess_x.row(unused).norm(), 0.0);
    EXPECT_EQ(result.hess_x.col(unused).norm(), 0.0);
  }
}

// The conventions the AutoDiff path documents, checked on their own.
TEST(FastDerivativesTest, FollowsAutoDiffConventions) {
  const Eigen::VectorXd xi = Eigen::VectorXd::Constant(1, 2.0);
  {
    // abs takes derivative +1 at 0.
    const auto constraint = MakeExpression("abs(x1)", 1, 1);
    const Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
    CompareWithAutoDiff(*constraint, x, xi, "abs at 0");
    EXPECT_EQ(constraint->GradientInX(x, xi).grad_x[0], 1.0);
  }
  {
    // min/max pass on the first argument's derivatives on a tie.
    const auto constraint = MakeExpression("min(2 * x1, x2) + max(x1, x2 - 1)", 2, 1);
    const Eigen::Vector2d x(1.0, 2.0);
    CompareWithAutoDiff(*constraint, x, xi, "min/max tie");
    EXPECT_EQ(constraint->GradientInX(x, xi).grad_x, Eigen::Vector2d(3.0, 0.0));
  }
  {
    // A non-constant exponent over a negative base: log(a) is NaN and stays
    // NaN even when the exponent's derivatives are zero (xi1).
    const auto constraint = MakeExpression("x1^xi1", 1, 1);
    const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, -2.0);
    CompareWithAutoDiff(*constraint, x, xi, "negative base");
    const ConstraintHessianInX result = constraint->HessianInX(x, xi);
    EXPECT_EQ(result.value, 4.0);
    EXPECT_TRUE(std::isnan(result.grad_x[0]));
  }
  {
    // A constant integer exponent works for negative bases.
    const auto constraint = MakeExpression("x1^3 + x1^0 + x1^1", 1, 1);
    const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, -2.0);
    EXPECT_TRUE(CompareWithAutoDiff(*constraint, x, xi, "integer exponent"));
    const ConstraintHessianInX result = constraint->HessianInX(x, xi);
    EXPECT_EQ(result.grad_x[0], 13.0);
    EXPECT_EQ(result.hess_x(0, 0), -12.0);
  }
  {
    // A constant base skips the base's derivative terms: 0^x1 at x1 = -1.
    const auto constraint = MakeExpression("0^x1", 1, 1);
    const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, -1.0);
    CompareWithAutoDiff(*constraint, x, xi, "zero base");
  }
}

// A deep right-nested program needs more jets than fit inline, and n = 20
// more doubles per jet: both take the heap scratch path.
TEST(FastDerivativesTest, DeepProgramsAndLargeDimensionsMatchAutoDiff) {
  ExpressionLimits limits;
  limits.max_depth = 2000;
  limits.max_nodes = 20000;
  std::string deep;
  for (int i = 0; i < 300; ++i) deep += Concatenate("x", std::to_string(1 + i % 2), " * (0.5 + ");
  deep += "sin(x1 * x2)";
  for (int i = 0; i < 300; ++i) deep += ")";
  for (const int n : {2, 3, 7}) {
    const auto constraint = MakeExpression(deep, n, 0, limits);
    ASSERT_NE(constraint, nullptr);
    ASSERT_GT(constraint->compiled().num_nodes(), 600u);
    std::mt19937_64 random(n);
    const Eigen::VectorXd x = RandomVector(n, 1.0, random);
    EXPECT_TRUE(CompareWithAutoDiff(*constraint, x, Eigen::VectorXd(), Concatenate("deep n=", std::to_string(n))));
  }

  const int n = 20;
  std::string wide = "0";
  for (int i = 1; i <= n; ++i) {
    wide += Concatenate(" + x", std::to_string(i), " * tanh(x", std::to_string(1 + i % n), " - xi1) / (2 + x",
                        std::to_string(1 + (3 * i) % n), "^2)");
  }
  const auto constraint = MakeExpression(wide, n, 1);
  ASSERT_NE(constraint, nullptr);
  std::mt19937_64 random(20);
  const Eigen::VectorXd x = RandomVector(n, 1.0, random), xi = RandomVector(1, 1.0, random);
  EXPECT_TRUE(CompareWithAutoDiff(*constraint, x, xi, "n=20"));
}

// The scratch buffers are per call: concurrent calls on one object agree
// with sequential ones.
TEST(FastDerivativesTest, ConcurrentCallsAgree) {
  const auto constraint = MakeExpression("exp(x1 * xi1) * sin(x2) / (1 + x3^2)", 3, 1);
  ASSERT_NE(constraint, nullptr);
  std::mt19937_64 random(11);
  std::vector<Eigen::VectorXd> points;
  std::vector<ConstraintHessianInX> expected;
  const Eigen::VectorXd xi = Eigen::VectorXd::Constant(1, 0.3);
  for (int i = 0; i < 200; ++i) {
    points.push_back(RandomVector(3, 1.0, random));
    expected.push_back(constraint->HessianInX(points.back(), xi));
  }
  std::array<int, 2> mismatches = {0, 0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      for (int repeat = 0; repeat < 50; ++repeat) {
        for (size_t i = 0; i < points.size(); ++i) {
          const ConstraintHessianInX result = constraint->HessianInX(points[i], xi);
          if (result.value != expected[i].value || result.grad_x != expected[i].grad_x ||
              result.hess_x != expected[i].hess_x) {
            ++mismatches[t];
          }
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches[0], 0);
  EXPECT_EQ(mismatches[1], 0);
}

std::unique_ptr<SvmConstraint> RandomSvm(int dimension, int count, std::mt19937_64& random) {
  Eigen::MatrixXd support_vectors(count, dimension);
  for (int l = 0; l < count; ++l) support_vectors.row(l) = RandomVector(dimension, 1.0, random).transpose();
  const Eigen::VectorXd coefficients = RandomVector(count, 1.0, random);
  const double intercept = RandomVector(1, 0.5, random)[0];
  const double gamma = 0.1 + std::abs(RandomVector(1, 2.0, random)[0]);
  StatusOr<std::unique_ptr<SvmConstraint>> svm = SvmConstraint::Create(support_vectors, coefficients, intercept, gamma);
  EXPECT_TRUE(svm.ok()) << svm.status().ToString();
  return svm.ok() ? std::move(svm).value() : nullptr;
}

TEST(FastDerivativesTest, SvmMatchesAutoDiff) {
  for (int dimension = 1; dimension <= 6; ++dimension) {
    for (const int count : {1, 5, 20}) {
      std::mt19937_64 random(100 * dimension + count);
      const auto svm = RandomSvm(dimension, count, random);
      ASSERT_NE(svm, nullptr);
      for (int point = 0; point < 5; ++point) {
        const Eigen::VectorXd x = RandomVector(dimension, 1.0, random);
        const Eigen::VectorXd xi = RandomVector(dimension, 0.5, random);
        EXPECT_TRUE(CompareWithAutoDiff(
            *svm, x, xi, Concatenate("svm d=", std::to_string(dimension), " L=", std::to_string(count))));
      }
    }
  }
}

// One support vector: C = c exp(-gamma r^2) + b written out by hand.
TEST(FastDerivativesTest, SvmClosedFormOnOneSupportVector) {
  Eigen::MatrixXd support_vectors(1, 2);
  support_vectors << 0.5, -1.0;
  const double coefficient = 1.5, gamma = 0.7;
  const auto svm = SvmConstraint::Create(support_vectors, Eigen::VectorXd::Constant(1, coefficient), 0.25, gamma);
  ASSERT_TRUE(svm.ok());
  const Eigen::Vector2d x(0.2, 0.4), xi(0.1, -0.3);
  const Eigen::Vector2d difference = x + xi - support_vectors.row(0).transpose();
  const double weight = coefficient * std::exp(-gamma * difference.squaredNorm());
  const ConstraintHessianInX result = (*svm)->HessianInX(x, xi);
  EXPECT_EQ(result.value, (*svm)->Eval(x, xi));
  EXPECT_TRUE(result.grad_x.isApprox(-2 * gamma * weight * difference, 1e-14));
  const Eigen::Matrix2d hessian =
      weight * (4 * gamma * gamma * difference * difference.transpose() - 2 * gamma * Eigen::Matrix2d::Identity());
  EXPECT_TRUE(result.hess_x.isApprox(hessian, 1e-14));
}

}  // namespace
}  // namespace drc
