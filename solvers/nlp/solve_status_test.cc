#include "solvers/nlp/solve_status.h"

#include <gtest/gtest.h>

#include <string>

namespace drc {
namespace {

// The names are the wire's solve status enum; they must not drift.
TEST(SolveStatusName, EveryStatusHasItsWireName) {
  EXPECT_EQ(std::string(SolveStatusName(SolveStatus::kOptimal)), "optimal");
  EXPECT_EQ(std::string(SolveStatusName(SolveStatus::kInfeasible)), "infeasible");
  EXPECT_EQ(std::string(SolveStatusName(SolveStatus::kIterationLimit)), "iteration_limit");
  EXPECT_EQ(std::string(SolveStatusName(SolveStatus::kTimeLimit)), "time_limit");
  EXPECT_EQ(std::string(SolveStatusName(SolveStatus::kNumericalError)), "numerical_error");
  EXPECT_EQ(std::string(SolveStatusName(SolveStatus::kCancelled)), "cancelled");
  EXPECT_EQ(std::string(SolveStatusName(static_cast<SolveStatus>(99))), "unknown");
}

}  // namespace
}  // namespace drc
