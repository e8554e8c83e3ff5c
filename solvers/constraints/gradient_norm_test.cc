// The fast overrides of UncertainConstraint::GradientNormInX (expression
// jets, the linear closed form) against the nested-AutoDiff base-class
// implementation, and against derivatives worked out by hand.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "solvers/constraints/constraint_derivatives.h"
#include "solvers/constraints/expression_constraint.h"
#include "solvers/constraints/linear_constraint.h"

namespace drc {
namespace {

// Entrywise agreement to 1e-12 relative to the largest of the entry, the
// reference's largest entry and 1: an entry obtained by cancellation is
// judged against the size of the terms that cancelled, which for the O(1)
// operands drawn here is at least about 1 (log(xi1 x1) has dg/dx = 0 only
// up to rounding of terms like 1 / x1^2).
constexpr double kRelativeTolerance = 1e-12;

template <typename... Parts>
std::string Concatenate(const Parts&... parts) {
  std::string out;
  ((out += parts), ...);
  return out;
}

void ExpectMatches(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected, const std::string& what,
                   const std::string& context, double least_scale = 0) {
  ASSERT_EQ(actual.rows(), expected.rows()) << context << ": " << what;
  ASSERT_EQ(actual.cols(), expected.cols()) << context << ": " << what;
  const double scale =
      std::max({1.0, least_scale, expected.size() == 0 ? 0.0 : expected.cwiseAbs().maxCoeff()});
  for (Eigen::Index i = 0; i < expected.rows(); ++i) {
    for (Eigen::Index j = 0; j < expected.cols(); ++j) {
      EXPECT_LE(std::abs(actual(i, j) - expected(i, j)),
                kRelativeTolerance * std::max(std::abs(expected(i, j)), scale))
          << context << ": " << what << "(" << i << ", " << j << ") = " << actual(i, j) << ", reference "
          << expected(i, j);
    }
  }
}

bool AllFinite(const GradientNormInX& r) {
  return std::isfinite(r.norm) && r.grad_xi.allFinite() && r.mixed.allFinite() && r.grad_x.allFinite() &&
         r.hess_x.allFinite();
}

// Compares the override with the base class's AutoDiff at (x, xi), with and
// without the Hessian. Where the reference is not finite (a domain error)
// the override must not be finite either, but the two may differ in which
// entries are NaN; returns false then.
bool CompareWithAutoDiff(const UncertainConstraint& constraint, const Eigen::VectorXd& x, const Eigen::VectorXd& xi,
                         const std::string& context) {
  for (const bool with_hessian : {false, true}) {
    const std::string where = Concatenate(context, with_hessian ? " (with Hessian)" : " (gradient only)");
    const GradientNormInX reference = constraint.UncertainConstraint::GradientNormInX(x, xi, with_hessian);
    const GradientNormInX fast = constraint.GradientNormInX(x, xi, with_hessian);
    if (!AllFinite(reference)) {
      EXPECT_FALSE(AllFinite(fast)) << where << ": finite where AutoDiff is not";
      return false;
    }
    EXPECT_LE(std::abs(fast.norm - reference.norm), kRelativeTolerance * std::max(1.0, reference.norm))
        << where << ": norm";
    ExpectMatches(fast.grad_xi, reference.grad_xi, "grad_xi", where);
    ExpectMatches(fast.mixed, reference.mixed, "mixed", where);
    ExpectMatches(fast.grad_x, reference.grad_x, "grad_x", where);
    // M'(I - uu')M / r cancels exactly where M has rank one along u (one
    // xi, or g and M aligned): judge against the size of M'M / r.
    const double projected_scale = reference.norm > 0 ? reference.mixed.squaredNorm() / reference.norm : 0.0;
    ExpectMatches(fast.hess_x, reference.hess_x, "hess_x", where, projected_scale);
    if (with_hessian) {
      EXPECT_EQ(fast.hess_x, fast.hess_x.transpose()) << where;
    } else {
      EXPECT_EQ(fast.hess_x.size(), 0) << where;
    }
  }
  return true;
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

// Expressions whose gradient norm depends on x in several ways: through
// products with xi, inside functions of x + xi, through powers and
// quotients in either operand.
const std::vector<std::string>& NamedExpressions() {
  static const std::vector<std::string> kTexts = {
      "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2",  // the paper's C_exp
      "exp(x1 * xi1) + exp(x2 - xi2)",
      "x1 * x2 * xi1 + xi1 * xi2 * x2 - x1 * xi2",
      "sin(x1 + xi1) * cos(x2 * xi2) + sin(xi1 * xi2)",
      "(x1 + xi1)^2 + (x2 - xi2)^3 + xi1^4 * x1",
      "pow(x1^2 + 1, xi1) + 2^(x2 * xi2)",
      "(abs(x1) + 0.5)^(xi1 + x2)",
      "sqrt(x1^2 + xi1^2 + 1) + sqrt(1.5 + x2 * xi2)",
      "(x1 + xi1) / (2 + x2^2 + xi2^2) + xi1 / (1.5 + x1^2)",
      "log(1 + (x1 * xi1)^2) + atan(x2 + xi2) + tanh(x1 * xi2)",
      "tan(0.3 * (x1 + xi2)) + sinh(x2 * xi1) * cosh(x1 - xi1)",
      "min(x1 * xi1, x2 + xi2) + max(xi1 * xi2, x1) - abs(x2 * xi1)",
      "3 / (2 + x1 * xi1 + xi2^2) - (x2 * xi2)^-2 + x1^0.5 * xi1",
  };
  return kTexts;
}

TEST(GradientNormTest, NamedExpressionsMatchAutoDiff) {
  for (const std::string& text : NamedExpressions()) {
    const auto constraint = MakeExpression(text, 2, 2);
    ASSERT_NE(constraint, nullptr);
    std::mt19937_64 random(7);
    int finite = 0;
    for (int point = 0; point < 8; ++point) {
      Eigen::VectorXd x = RandomVector(2, 1.5, random);
      x[0] = std::abs(x[0]) + 0.1;  // x1^0.5 above
      finite += CompareWithAutoDiff(*constraint, x, RandomVector(2, 1.0, random), text);
    }
    EXPECT_GE(finite, 6) << text;
  }
}

// The same expressions with x and xi padded: the run-time-sized code
// (n = 6) and unused xi entries (zero rows of mixed).
TEST(GradientNormTest, LargerDimensionsMatchAutoDiff) {
  for (const std::string& text : NamedExpressions()) {
    for (const auto& [n, m] : std::vector<std::pair<int, int>>{{3, 2}, {4, 3}, {6, 4}}) {
      const auto constraint = MakeExpression(text, n, m);
      ASSERT_NE(constraint, nullptr);
      std::mt19937_64 random(n * 10 + m);
      Eigen::VectorXd x = RandomVector(n, 1.0, random);
      x[0] = std::abs(x[0]) + 0.1;
      CompareWithAutoDiff(*constraint, x, RandomVector(m, 1.0, random),
                          Concatenate(text, " n=", std::to_string(n), " m=", std::to_string(m)));
    }
  }
}

// Random compositions of every operator and function, with x and xi leaves.
TEST(GradientNormTest, RandomExpressionsMatchAutoDiff) {
  // clang-format off
  static const std::vector<std::string> kForms = {
      "(A + B)", "(A - B)", "(A * B)", "(A / (1.5 + B^2))", "-(A)", "(abs(A) + 0.5)^(B)", "(A)^2", "(A)^3",
      "(abs(A) + 0.5)^-1.5", "(A)^1", "(A)^0", "pow(abs(A) + 0.5, B)", "2^(A)", "exp(A)", "log(abs(A) + 0.5)",
      "sqrt(abs(A) + 0.25)", "abs(A)", "sin(A)", "cos(A)", "tan(0.5 * A)", "tanh(A)", "sinh(A)", "cosh(A)",
      "atan(A)", "min(A, B)", "max(A, B)", "min(A, 0.5)", "(A * 3 / 2)", "(A / B)", "(3 / (2 + A^2))",
      // Bare domains: NaN or infinite for some random operands.
      "log(A)", "sqrt(A)", "(A)^(B)", "(A)^-2",
  };
  // clang-format on
  int cases = 0, finite = 0;
  for (int n = 1; n <= 5; ++n) {
    for (int m = 1; m <= 3; ++m) {
      std::mt19937_64 random(100 * n + m);
      auto uniform = [&](int count) { return std::uniform_int_distribution<int>(0, count - 1)(random); };
      std::function<std::string(int)> generate = [&](int depth) -> std::string {
        if (depth <= 0 || uniform(5) == 0) {
          const int choice = uniform(10);
          if (choice < 4) return Concatenate("x", std::to_string(1 + uniform(n)));
          if (choice < 8) return Concatenate("xi", std::to_string(1 + uniform(m)));
          return choice == 8 ? "0.75" : "2";
        }
        std::string out;
        for (const char c : kForms[uniform(static_cast<int>(kForms.size()))]) {
          out += (c == 'A' || c == 'B') ? Concatenate("(", generate(depth - 1), ")") : std::string(1, c);
        }
        return out;
      };
      for (int e = 0; e < 40; ++e) {
        const std::string text = generate(1 + e % 5);
        const auto constraint = MakeExpression(text, n, m);
        ASSERT_NE(constraint, nullptr);
        for (int point = 0; point < 2; ++point) {
          ++cases;
          finite += CompareWithAutoDiff(*constraint, RandomVector(n, 1.5, random), RandomVector(m, 1.0, random),
                                        Concatenate("n=", std::to_string(n), " m=", std::to_string(m), " ", text));
        }
      }
    }
  }
  EXPECT_GT(finite, cases * 6 / 10) << finite << " of " << cases;
  EXPECT_LT(finite, cases) << "no domain errors drawn";
}

// C = xi1 x1^2 + xi2 sin(x2): g = (x1^2, sin x2), M = diag(2 x1, cos x2),
// r = sqrt(s) with s = x1^4 + sin^2 x2, so dr/dx = grad s / (2r) and
// d2r/dx2 = hess s / (2r) - grad s grad s' / (4 r^3).
TEST(GradientNormTest, ClosedFormByHand) {
  const auto constraint = MakeExpression("xi1 * x1^2 + xi2 * sin(x2)", 2, 2);
  ASSERT_NE(constraint, nullptr);
  const double x1 = 0.8, x2 = -1.1;
  const Eigen::Vector2d x(x1, x2), xi(0.4, -0.9);
  const GradientNormInX r = EvalGradientNorm(*constraint, x, xi, true);
  const double s = std::pow(x1, 4) + std::sin(x2) * std::sin(x2), root = std::sqrt(s);
  const Eigen::Vector2d grad_s(4 * std::pow(x1, 3), std::sin(2 * x2));
  const Eigen::Matrix2d hess_s = Eigen::Vector2d(12 * x1 * x1, 2 * std::cos(2 * x2)).asDiagonal();
  EXPECT_NEAR(r.norm, root, 1e-15);
  EXPECT_TRUE(r.grad_xi.isApprox(Eigen::Vector2d(x1 * x1, std::sin(x2)), 1e-15));
  EXPECT_TRUE(r.mixed.isApprox(Eigen::Matrix2d(Eigen::Vector2d(2 * x1, std::cos(x2)).asDiagonal()), 1e-15));
  EXPECT_TRUE(r.grad_x.isApprox(grad_s / (2 * root), 1e-14)) << r.grad_x.transpose();
  const Eigen::Matrix2d hessian = hess_s / (2 * root) - grad_s * grad_s.transpose() / (4 * s * root);
  EXPECT_TRUE(r.hess_x.isApprox(hessian, 1e-14)) << r.hess_x;

  // C_exp: g = (0.1 e, -1), e = exp(0.1 (x1 + xi1)); only x1 matters:
  // s = 0.01 e^2 + 1, ds/dx1 = 0.002 e^2, d2s/dx1^2 = 0.0004 e^2.
  const auto paper = MakeExpression("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
  ASSERT_NE(paper, nullptr);
  const GradientNormInX p = EvalGradientNorm(*paper, x, xi, true);
  const double e = std::exp(0.1 * (x1 + xi[0]));
  const double sp = 0.01 * e * e + 1, rp = std::sqrt(sp), dsp = 0.002 * e * e, d2sp = 0.0004 * e * e;
  EXPECT_NEAR(p.norm, rp, 1e-15);
  EXPECT_NEAR(p.grad_x[0], dsp / (2 * rp), 1e-15);
  EXPECT_EQ(p.grad_x[1], 0.0);
  EXPECT_NEAR(p.hess_x(0, 0), d2sp / (2 * rp) - dsp * dsp / (4 * sp * rp), 1e-15);
  EXPECT_EQ(p.hess_x(0, 1), 0.0);
  EXPECT_EQ(p.hess_x(1, 1), 0.0);
}

// EvalGradientNorm, which the NLP rows call, takes the override.
TEST(GradientNormTest, EvalGradientNormUsesTheOverride) {
  const auto constraint = MakeExpression("exp(x1 * xi1) * sin(x2 + xi2)", 2, 2);
  ASSERT_NE(constraint, nullptr);
  const Eigen::Vector2d x(0.3, -0.4), xi(0.2, 0.5);
  for (const bool with_hessian : {false, true}) {
    const GradientNormInX via_eval = EvalGradientNorm(*constraint, x, xi, with_hessian);
    const GradientNormInX jets = constraint->compiled().GradientNormInX(x, xi, with_hessian);
    EXPECT_EQ(via_eval.norm, jets.norm);
    EXPECT_EQ(via_eval.grad_x, jets.grad_x);
    EXPECT_EQ(via_eval.hess_x, jets.hess_x);
  }
}

// Where grad_xi C vanishes (or there is no xi, or C is constant) r is not
// differentiable: zeros of the right sizes, as the AutoDiff path gives.
TEST(GradientNormTest, DegenerateCasesMatchAutoDiff) {
  struct Case {
    std::string text;
    int m;
    Eigen::Vector2d x;
  };
  const std::vector<Case> cases = {
      {"x1 * xi1 + x2^2", 1, Eigen::Vector2d(0.0, 1.0)},    // g = 0 at x1 = 0
      {"x1^2 + sin(x2)", 0, Eigen::Vector2d(0.5, 1.0)},     // m = 0
      {"3 * pi - 2", 2, Eigen::Vector2d(0.5, 1.0)},          // constant
      {"max(x1 * xi1, 5)", 1, Eigen::Vector2d(0.5, 1.0)},   // max picks a constant
      {"x1^2 + x2 * 0", 2, Eigen::Vector2d(0.5, 1.0)},      // ignores xi
  };
  for (const Case& c : cases) {
    const auto constraint = MakeExpression(c.text, 2, c.m);
    ASSERT_NE(constraint, nullptr);
    const Eigen::VectorXd xi = Eigen::VectorXd::Constant(c.m, 0.7);
    for (const bool with_hessian : {false, true}) {
      const GradientNormInX reference = constraint->UncertainConstraint::GradientNormInX(c.x, xi, with_hessian);
      const GradientNormInX fast = constraint->GradientNormInX(c.x, xi, with_hessian);
      EXPECT_EQ(fast.norm, 0.0) << c.text;
      EXPECT_EQ(fast.norm, reference.norm) << c.text;
      EXPECT_EQ(fast.grad_xi, reference.grad_xi) << c.text;
      EXPECT_EQ(fast.mixed, reference.mixed) << c.text;
      EXPECT_EQ(fast.grad_x, reference.grad_x) << c.text;
      EXPECT_EQ(fast.hess_x, reference.hess_x) << c.text;
    }
  }
}

// A deep program needs more numbers than fit inline: the heap path.
TEST(GradientNormTest, DeepProgramsMatchAutoDiff) {
  ExpressionLimits limits;
  limits.max_depth = 2000;
  limits.max_nodes = 20000;
  std::string deep;
  for (int i = 0; i < 200; ++i) deep += Concatenate(i % 2 ? "xi1" : "x2", " * (0.5 + ");
  deep += "sin(x1 * xi2)";
  for (int i = 0; i < 200; ++i) deep += ")";
  const auto constraint = MakeExpression(deep, 2, 2, limits);
  ASSERT_NE(constraint, nullptr);
  EXPECT_TRUE(CompareWithAutoDiff(*constraint, Eigen::Vector2d(0.4, 0.9), Eigen::Vector2d(1.05, 0.3), "deep"));
}

// The scratch buffers are per call: concurrent calls on one object agree
// with sequential ones.
TEST(GradientNormTest, ConcurrentCallsAgree) {
  const auto constraint = MakeExpression("exp(x1 * xi1) * sin(x2 - xi2) / (1 + x3^2 + xi1^2)", 3, 2);
  ASSERT_NE(constraint, nullptr);
  std::mt19937_64 random(11);
  std::vector<Eigen::VectorXd> points;
  std::vector<GradientNormInX> expected;
  const Eigen::Vector2d xi(0.3, -0.6);
  for (int i = 0; i < 100; ++i) {
    points.push_back(RandomVector(3, 1.0, random));
    expected.push_back(constraint->GradientNormInX(points.back(), xi, true));
  }
  std::array<int, 2> mismatches = {0, 0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      for (int repeat = 0; repeat < 50; ++repeat) {
        for (size_t i = 0; i < points.size(); ++i) {
          const GradientNormInX result = constraint->GradientNormInX(points[i], xi, true);
          if (result.norm != expected[i].norm || result.grad_x != expected[i].grad_x ||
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

TEST(GradientNormTest, LinearIsClosedForm) {
  auto linear = LinearConstraint::Create(Eigen::Vector3d(1, -2, 0.5), Eigen::Vector2d(3, 4), 0.5);
  ASSERT_TRUE(linear.ok());
  const Eigen::Vector3d x(0.3, 0.7, -1);
  const Eigen::Vector2d xi(-1, 2);
  for (const bool with_hessian : {false, true}) {
    const GradientNormInX fast = (*linear)->GradientNormInX(x, xi, with_hessian);
    const GradientNormInX reference = (*linear)->UncertainConstraint::GradientNormInX(x, xi, with_hessian);
    EXPECT_EQ(fast.norm, 5.0);
    EXPECT_EQ(fast.norm, reference.norm);
    EXPECT_EQ(fast.grad_xi, reference.grad_xi);
    EXPECT_EQ(fast.mixed, reference.mixed);
    EXPECT_EQ(fast.grad_x, reference.grad_x);
    EXPECT_EQ(fast.hess_x, reference.hess_x);
  }
  auto plain = LinearConstraint::CreatePlain(Eigen::Vector2d(1, 2), 1);
  ASSERT_TRUE(plain.ok());
  const GradientNormInX none = (*plain)->GradientNormInX(Eigen::Vector2d(1, 1), Eigen::VectorXd(), true);
  EXPECT_EQ(none.norm, 0.0);
  EXPECT_EQ(none.grad_xi.size(), 0);
  EXPECT_EQ(none.hess_x, Eigen::Matrix2d::Zero());
}

}  // namespace
}  // namespace drc
