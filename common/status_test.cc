#include "common/status.h"

#include <string>

#include <gtest/gtest.h>

namespace drc {
namespace {

TEST(StatusOr, HoldsAValueOrAFailure) {
  StatusOr<int> value(7);
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(*value, 7);
  StatusOr<int> failure(Status::Invalid("/x/0", "must be a finite number"));
  EXPECT_FALSE(failure.ok());
  EXPECT_EQ(failure.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(failure.status().field(), "/x/0");
}

TEST(StatusOrDeathTest, UsingTheValueOfAFailureEndsWithItsStatusNotACrash) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const StatusOr<std::string> missing(Status(StatusCode::kNotFound, "cannot open bench/data/p-exp-scenarios.json"));
  EXPECT_DEATH((void)missing->size(),
               "the value of a failed StatusOr was used; its status: not_found.*cannot open "
               "bench/data/p-exp-scenarios.json");
  EXPECT_DEATH((void)*missing, "failed StatusOr");
}

}  // namespace
}  // namespace drc
