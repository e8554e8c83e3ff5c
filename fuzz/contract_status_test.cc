#include "fuzz/contract_status.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"

namespace drc::fuzz {
namespace {

using ::testing::Not;

TEST(ContractStatusTest, ABrokenContractIsInternalWithWhyAndField) {
  const Status broken = ContractBroken("Compile's error names a field", "/expr");
  EXPECT_EQ(broken.code(), StatusCode::kInternal);
  EXPECT_EQ(broken.message(), "contract broken: Compile's error names a field");
  EXPECT_EQ(broken.field(), "/expr");
  EXPECT_EQ(ContractBroken("no field").field(), "");
}

TEST(ContractStatusTest, HoldsContractMatchesOnlyOk) {
  EXPECT_THAT(Status(), HoldsContract());
  EXPECT_THAT(ContractBroken("why"), Not(HoldsContract()));
}

TEST(ContractStatusDeathTest, AbortIfBrokenAbortsWithTheWhyAndReturnsOnOk) {
  AbortIfBroken(Status());
  EXPECT_DEATH(AbortIfBroken(ContractBroken("the Hessian is not symmetric", "/x/1")),
               "internal at /x/1: contract broken: the Hessian is not symmetric");
}

}  // namespace
}  // namespace drc::fuzz
