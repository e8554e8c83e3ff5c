#include "fuzz/expression_contract.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"

namespace drc::fuzz {
namespace {

TEST(ExpressionContractTest, InputPacksDimensionsAndPointInTheFirstByte) {
  const std::string input = ExpressionInput(3, 5, 2, "x1 + xi5");
  ASSERT_EQ(input.size(), 9u);
  EXPECT_EQ(static_cast<unsigned char>(input[0]), 3 | (5 << 3) | (2 << 6));
  EXPECT_EQ(input.substr(1), "x1 + xi5");
}

TEST(ExpressionContractTest, HoldsForFormulasAtEveryPoint) {
  for (const char* text : {"-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", "(x1 - 2)^2 + (x2 - 1)^2", "x1^x2",
                           "min(x1, xi1) * max(x2, 3) / abs(x1)", "sqrt(log(x1))", "pow(-x1, 3) + 2^-1*pi"}) {
    for (int point = 0; point < 4; ++point) {
      EXPECT_THAT(CheckExpressionContract(ExpressionInput(2, 2, point, text)), HoldsContract()) << text;
      EXPECT_THAT(CheckExpressionContract(ExpressionInput(6, 3, point, text)), HoldsContract()) << text;
    }
  }
}

TEST(ExpressionContractTest, HoldsForTextsTheCompilerRefuses) {
  for (const char* text : {"", "x1 +", "x3", "xi1", "foo(x1)", "1e999", "((((((", "x1 $ 2", "pow(x1)"}) {
    EXPECT_THAT(CheckExpressionContract(ExpressionInput(2, 0, 0, text)), HoldsContract()) << text;
  }
  EXPECT_THAT(CheckExpressionContract(""), HoldsContract());
  EXPECT_THAT(CheckExpressionContract(ExpressionInput(1, 0, 0, std::string(5000, '1'))), HoldsContract());
}

TEST(ExpressionContractTest, AbsOfNegativeZeroIsPositiveZeroOnEveryPath) {
  // -0^x1 at x1 = 0.5 is -0; |-0| must be +0 for the Hessian's jets as for
  // Evaluate<double>, or 1/|-0| is -inf on one path and +inf on the other
  // (a fuzzer's finding, fuzz/regressions/expression/).
  EXPECT_THAT(CheckExpressionContract(ExpressionInput(1, 7, 0, "1/abs(-0^x1)")), HoldsContract());
  EXPECT_THAT(CheckExpressionContract(ExpressionInput(1, 7, 0, "99-abs(-0^--x1)---2/-1^--29/abs(-0^--x1)")),
              HoldsContract());
}

}  // namespace
}  // namespace drc::fuzz
