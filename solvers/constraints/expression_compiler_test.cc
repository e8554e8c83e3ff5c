#include "solvers/constraints/expression_compiler_internal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "solvers/constraints/expression.h"
#include "solvers/constraints/expression_test_helpers.h"

namespace drc {
namespace {

using namespace expression_testing;
using internal::ExpressionOpcode;
using internal::ExpressionProgram;

TEST(CompiledExpression, PrecedenceAssociativityAndLiterals) {
  const Eigen::Vector2d x(3, -2);
  const Eigen::VectorXd xi = AsVector(0.5);
  const struct {
    const char* text;
    double expected;
  } cases[] = {
      {"1 - 2 - 3", -4},
      {"8 / 4 / 2", 1},
      {"2 * 3 + 4 * 5", 26},
      {"2 + 3 * 4", 14},
      {"(2 + 3) * 4", 20},
      {"2 ^ 3 ^ 2", 512},
      {"(2 ^ 3) ^ 2", 64},
      {"-2 ^ 2", -4},
      {"-x1^2", -9},
      {"(-x1)^2", 9},
      {"x2^2", 4},
      {"x2^3", -8},
      {"x2^-1", -0.5},
      {"2^-1", 0.5},
      {"-2^-2", -0.25},
      {"2^x1", 8},
      {"pow(x2, 2)", 4},
      {"pow(x2, 1 + 2)", -8},
      {"-x1 * -x2", -6},
      {"--x1", 3},
      {"+x1", 3},
      {"-+-x1", 3},
      {"2 * -3", -6},
      {"x1 - -x2", 1},
      {"x1 / x2 * xi1", -0.75},
      {"x1 - x2 * xi1 ^ 2", 3.5},
      {"2 * x1 ^ 2 / 3", 6},
      {"min(x1, x2) + 10 * max(x1, x2)", 28},
      {"1e-3 + .5 + 2.5E+4 + 1. + 3", 25004.501},
      {"1E2 + 2e+1 + 5e-1", 120.5},
      {"1e-999", 0},
      {"pi", std::numbers::pi},
      {" \t x1\n*\r2 ", 6},
      {"xi1 * 2^2", 2},
      {"sqrt(abs(x2) * 8)", 4},
  };
  for (const auto& c : cases) {
    EXPECT_DOUBLE_EQ(EvaluateText(c.text, x, xi), c.expected) << c.text;
  }
}

TEST(CompiledExpression, RejectsBadExpressionsWithExactMessages) {
  const struct {
    std::string text;
    int num_x, num_xi;
    std::string message;
  } cases[] = {
      {"", 2, 1, "expression is empty"},
      {" \t\n ", 2, 1, "expression is empty"},
      {"x1 + ()", 2, 1, "position 7: unexpected token ')'"},
      {"y", 2, 1, "position 1: unknown name 'y'"},
      {"x1+x3", 2, 1, "position 4: index 3 of x is out of range (n = 2)"},
      {"x0", 2, 1, "position 1: index 0 of x is out of range (n = 2)"},
      {"2 * xi0", 2, 1, "position 5: index 0 of xi is out of range (m = 1)"},
      {"xi2", 2, 1, "position 1: index 2 of xi is out of range (m = 1)"},
      {"x1 + xi1", 2, 0, "position 6: index 1 of xi is out of range (m = 0)"},
      {"x99999999999", 2, 1, "position 1: index 99999999999 of x is out of range (n = 2)"},
      {"(x1 + x2", 2, 1, "position 9: expected ')' but found end of input"},
      {"(x1 + x2 x1)", 2, 1, "position 10: expected ')' but found 'x1'"},
      {"exp(x1, x2)", 2, 1, "position 1: function 'exp' takes 1 argument, got 2"},
      {"pow(x1)", 2, 1, "position 1: function 'pow' takes 2 arguments, got 1"},
      {"2 * sin()", 2, 1, "position 5: function 'sin' takes 1 argument, got 0"},
      {"max(x1, x2, 3)", 2, 1, "position 1: function 'max' takes 2 arguments, got 3"},
      {"exp + 1", 2, 1, "position 5: expected '(' after 'exp' but found '+'"},
      {"exp", 2, 1, "position 4: expected '(' after 'exp' but found end of input"},
      {"min(x1 x2)", 2, 1, "position 8: expected ',' or ')' but found 'x2'"},
      {"min(x1,", 2, 1, "position 8: unexpected end of input"},
      {"x1 +", 2, 1, "position 5: unexpected end of input"},
      {"x1 ^", 2, 1, "position 5: unexpected end of input"},
      {"-", 2, 1, "position 2: unexpected end of input"},
      {"x1 x2", 2, 1, "position 4: unexpected token 'x2'"},
      {"2x1", 2, 1, "position 2: unexpected token 'x1'"},
      {"x1)", 2, 1, "position 3: unexpected token ')'"},
      {"x1 , x2", 2, 1, "position 4: unexpected token ','"},
      {"* x1", 2, 1, "position 1: unexpected token '*'"},
      {"x1 ** 2", 2, 1, "position 5: unexpected token '*'"},
      {"pi(2)", 2, 1, "position 3: unexpected token '('"},
      {"x1(2)", 2, 1, "position 3: unexpected token '('"},
      {"1.5.2", 2, 1, "position 4: unexpected token '.2'"},
      {"x1 # 2", 2, 1, "position 4: unexpected character '#'"},
      {".", 2, 1, "position 1: unexpected character '.'"},
      {"x1 + \x01", 2, 1, "position 6: unexpected character '\\x01'"},
      {"x1 = 2", 2, 1, "position 4: unexpected character '='"},
      {"1e999", 2, 1, "position 1: number '1e999' is out of range"},
      {"-1e400 + x1", 2, 1, "position 2: number '1e400' is out of range"},
      {"0.0000001e316", 2, 1, "position 1: number '0.0000001e316' is out of range"},
      {"1e", 2, 1, "position 1: malformed number '1e'"},
      {"1e+ 2", 2, 1, "position 1: malformed number '1e+'"},
      {"x", 2, 1, "position 1: unknown name 'x'"},
      {"xi", 2, 1, "position 1: unknown name 'xi'"},
      {"x01", 2, 1, "position 1: unknown name 'x01'"},
      {"X1", 2, 1, "position 1: unknown name 'X1'"},
      {"e", 2, 1, "position 1: unknown name 'e'"},
      {"x1y", 2, 1, "position 1: unknown name 'x1y'"},
      {"ln(x1)", 2, 1, "position 1: unknown name 'ln'"},
      {"1 + " + std::string(40, 'a'), 2, 1,
       "position 5: unknown name '" + std::string(32, 'a') + "...'"},
  };
  for (const auto& c : cases) {
    const StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(c.text, c.num_x, c.num_xi);
    ASSERT_FALSE(compiled.ok()) << c.text;
    EXPECT_EQ(compiled.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_EQ(compiled.status().field(), "") << c.text;
    EXPECT_EQ(compiled.status().message(), c.message) << c.text;
  }
}

std::string MessageOf(const std::string& text, const ExpressionLimits& limits = {}) {
  const StatusOr<CompiledExpression> compiled = CompiledExpression::Compile(text, 1, 0, limits);
  return compiled.ok() ? "ok" : compiled.status().message();
}

TEST(CompiledExpression, Limits) {
  const ExpressionLimits defaults;
  EXPECT_EQ(defaults.max_length, 4096);
  EXPECT_EQ(defaults.max_depth, 64);
  EXPECT_EQ(defaults.max_nodes, 2048);

  // Length counts bytes, whitespace included.
  EXPECT_EQ(MessageOf("x1" + std::string(4094, ' ')), "ok");
  EXPECT_EQ(MessageOf("x1" + std::string(4095, ' ')), "expression is longer than 4096 characters");
  EXPECT_EQ(MessageOf(std::string(5000, ' ')), "expression is longer than 4096 characters");
  EXPECT_EQ(MessageOf("x1 + 1", ExpressionLimits{.max_length = 5}), "expression is longer than 5 characters");

  // Depth: parentheses, calls, signs and exponents each add a level.
  EXPECT_EQ(MessageOf(Repeat("(", 64) + "x1" + Repeat(")", 64)), "ok");
  EXPECT_EQ(MessageOf(Repeat("(", 65) + "x1" + Repeat(")", 65)), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf(Repeat("exp(", 64) + "x1" + Repeat(")", 64)), "ok");
  EXPECT_EQ(MessageOf(Repeat("exp(", 65) + "x1" + Repeat(")", 65)), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf(Repeat("-", 64) + "x1"), "ok");
  EXPECT_EQ(MessageOf(Repeat("-", 65) + "x1"), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf("x1" + Repeat("^1", 64)), "ok");
  EXPECT_EQ(MessageOf("x1" + Repeat("^1", 65)), "expression nests deeper than 64");
  EXPECT_EQ(MessageOf("((x1))", ExpressionLimits{.max_depth = 1}), "expression nests deeper than 1");
  // A long flat sum is not deep.
  EXPECT_EQ(MessageOf("x1" + Repeat("+x1", 1000)), "ok");

  // Nodes are counted before folding: 1023 sums of 1024 names, one sign.
  EXPECT_EQ(MessageOf("-x1" + Repeat("+x1", 1023)), "ok");
  EXPECT_EQ(MessageOf("-x1" + Repeat("+x1", 1024)), "expression has more than 2048 nodes");
  EXPECT_EQ(MessageOf("1" + Repeat("+1", 1024)), "expression has more than 2048 nodes");
  EXPECT_EQ(MessageOf("exp(x1) * 2", ExpressionLimits{.max_nodes = 3}), "expression has more than 3 nodes");
  EXPECT_EQ(MessageOf("exp(x1) * 2", ExpressionLimits{.max_nodes = 4}), "ok");
}

TEST(CompiledExpression, FoldsConstantsAndReportsIndices) {
  const CompiledExpression folded = MustCompile("x1 * (2 + 3) - exp(0) * 2^3", 1, 0);
  EXPECT_EQ(folded.num_nodes(), 5u);  // x1 5 * 8 -
  EXPECT_DOUBLE_EQ(folded.Evaluate<double>(AsVector(2), Eigen::VectorXd()), 2);
  EXPECT_EQ(MustCompile("-(2^0.5)", 0, 0).num_nodes(), 1u);
  EXPECT_EQ(MustCompile("x1^(1 + 1)", 1, 0).num_nodes(), 2u);  // constant exponent fused into the power
  const CompiledExpression indices = MustCompile("x2 + xi3 * x1", 3, 4);
  EXPECT_EQ(indices.max_x_index(), 2);
  EXPECT_EQ(indices.max_xi_index(), 3);
  const CompiledExpression constant = MustCompile("3", 2, 2);
  EXPECT_EQ(constant.max_x_index(), 0);
  EXPECT_EQ(constant.max_xi_index(), 0);
  // Only max_*_index entries are needed.
  EXPECT_DOUBLE_EQ(constant.Evaluate<double>(Eigen::VectorXd(), Eigen::VectorXd()), 3);
  // Copies evaluate like the original.
  const CompiledExpression copy = folded;
  EXPECT_DOUBLE_EQ(copy.Evaluate<double>(AsVector(2), Eigen::VectorXd()), 2);
}

// The program itself: postfix order, folding, pooled constants, stack depth.
StatusOr<ExpressionProgram> Program(std::string_view text, int num_x = 2, int num_xi = 2) {
  return internal::CompileExpressionProgram(text, num_x, num_xi, ExpressionLimits{});
}

TEST(CompileExpressionProgram, EmitsFoldedPostfix) {
  using Op = ExpressionOpcode;
  const StatusOr<ExpressionProgram> program = Program("x2 * (1 + 2) - xi1^(1 + 1) / exp(0)");
  ASSERT_TRUE(program.ok()) << program.status().ToString();
  const std::vector<Op> opcodes = {Op::kX, Op::kConstant, Op::kMultiply, Op::kXi, Op::kPowConstant,
                                   Op::kConstant, Op::kDivide, Op::kSubtract};
  ASSERT_EQ(program->instructions.size(), opcodes.size());
  for (size_t i = 0; i < opcodes.size(); ++i) EXPECT_EQ(program->instructions[i].opcode, opcodes[i]) << i;
  EXPECT_EQ(program->instructions[0].operand, 1);  // x2 is x[1]
  EXPECT_EQ(program->instructions[3].operand, 0);  // xi1 is xi[0]
  // 3, 2 and 1 pooled in order of first use; the exponent 2 and exp(0) = 1.
  EXPECT_EQ(program->constants, (std::vector<double>{3, 2, 1}));
  EXPECT_EQ(program->instructions[1].operand, 0);
  EXPECT_EQ(program->instructions[4].operand, 1);
  EXPECT_EQ(program->instructions[5].operand, 2);
  EXPECT_EQ(program->max_stack, 3);  // x2*3, xi1^2, 1
  EXPECT_EQ(program->max_x_index, 2);
  EXPECT_EQ(program->max_xi_index, 1);
}

TEST(CompileExpressionProgram, PoolsConstantsBitwise) {
  const StatusOr<ExpressionProgram> program = Program("x1 * 0 + x1 * -0 + x1 * 0 + 2 * x1 ^ -0");
  ASSERT_TRUE(program.ok()) << program.status().ToString();
  ASSERT_EQ(program->constants.size(), 3u);
  EXPECT_EQ(program->constants[0], 0);
  EXPECT_FALSE(std::signbit(program->constants[0]));
  EXPECT_TRUE(std::signbit(program->constants[1]));
  EXPECT_EQ(program->constants[2], 2);
}

TEST(CompileExpressionProgram, FailsAsCompileDoes) {
  const StatusOr<ExpressionProgram> program = Program("x1 + x3");
  ASSERT_FALSE(program.ok());
  EXPECT_EQ(program.status().message(), "position 6: index 3 of x is out of range (n = 2)");
  EXPECT_EQ(Program("x1", -1, 0).status().message(), "variable counts must be non-negative (n = -1, m = 0)");
}

}  // namespace
}  // namespace drc
