#include "operations/request_fields.h"

#include <string>

#include <gtest/gtest.h>

namespace drc::operations {
namespace {

std::string RequestField(const std::string& solver_field) {
  return InRequestTerms(Status::Invalid(solver_field, "bad")).field();
}

TEST(InRequestTerms, SpellsUnrenamedPathsAsPointers) {
  EXPECT_EQ(RequestField("horizon"), "/horizon");
  EXPECT_EQ(RequestField("system.A"), "/system/A");
  EXPECT_EQ(RequestField("constraints[2].method.grid.margin"), "/constraints/2/method/grid/margin");
  EXPECT_EQ(RequestField("input_bounds"), "/input_bounds");
  EXPECT_EQ(RequestField("options"), "/options");
  EXPECT_EQ(RequestField("noise.covariance"), "/noise/covariance");
  EXPECT_EQ(RequestField("x"), "/x");
}

TEST(InRequestTerms, RenamesTheSolversTermsByTheTable) {
  EXPECT_EQ(RequestField("input_lower"), "/input_bounds/lower");
  EXPECT_EQ(RequestField("input_upper[1]"), "/input_bounds/upper/1");
  EXPECT_EQ(RequestField("x0"), "/initial_state");
  EXPECT_EQ(RequestField("samples"), "/scenarios/error_samples");
  EXPECT_EQ(RequestField("options.count"), "/scenarios/count");
  EXPECT_EQ(RequestField("options.steps"), "/horizon");
  EXPECT_EQ(RequestField("closed_loop"), "/system");
}

TEST(InRequestTerms, MatchesWholeMembersOnly) {
  // "x0" is not a prefix of "x", nor "samples" of "samples_seen".
  EXPECT_EQ(RequestField("samples_seen"), "/samples_seen");
  EXPECT_EQ(RequestField("options.counts"), "/options/counts");
}

TEST(InRequestTerms, KeepsPointersEmptyFieldsCodesAndMessages) {
  EXPECT_EQ(RequestField("/runs"), "/runs");
  EXPECT_EQ(RequestField("/plant/noise/covariance"), "/plant/noise/covariance");
  const Status no_field = InRequestTerms(Status(StatusCode::kInternal, "broken"));
  EXPECT_EQ(no_field.field(), "");
  EXPECT_EQ(no_field.code(), StatusCode::kInternal);
  const Status exhausted = InRequestTerms(Status(StatusCode::kResourceExhausted, "too many", "options.count"));
  EXPECT_EQ(exhausted.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(exhausted.message(), "too many");
  EXPECT_EQ(exhausted.field(), "/scenarios/count");
}

}  // namespace
}  // namespace drc::operations
