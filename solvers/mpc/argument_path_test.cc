#include "solvers/mpc/argument_path.h"

#include <gtest/gtest.h>

namespace drc {
namespace {

TEST(ArgumentPath, MembersAndElements) {
  EXPECT_EQ(ArgumentMember("", "horizon"), "horizon");
  EXPECT_EQ(ArgumentMember("state", "plan"), "state.plan");
  EXPECT_EQ(ArgumentElement("input_upper", 3), "input_upper[3]");
  EXPECT_EQ(ArgumentMember(ArgumentElement("constraints", 12), "method"), "constraints[12].method");
}

TEST(ArgumentPath, NestedArgumentTurnsALowerLayersFieldIntoAPath) {
  const Status bad = Status::Invalid("/grid/margin", "too large");
  const Status nested = NestedArgument(bad, "constraints[0].method");
  EXPECT_EQ(nested.field(), "constraints[0].method.grid.margin");
  EXPECT_EQ(nested.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(nested.message(), "too large");
  EXPECT_EQ(NestedArgument(Status::Invalid("/layers/0/weights/1/2", "m"), "constraint").field(),
            "constraint.layers[0].weights[1][2]");
  EXPECT_EQ(NestedArgument(Status::Invalid("", "m"), "constraints[1].method").field(), "constraints[1].method");
  EXPECT_EQ(NestedArgument(Status::Invalid("/system/A", "m"), "").field(), "system.A");
  // A field that already is a path goes under the argument as it is.
  EXPECT_EQ(NestedArgument(Status::Invalid("method.epsilon", "m"), "constraints[2]").field(),
            "constraints[2].method.epsilon");
  EXPECT_EQ(NestedArgument(Status::Invalid("[3]", "m"), "samples").field(), "samples[3]");
  // An ok status stays ok, with no field.
  EXPECT_TRUE(NestedArgument(Status(), "constraints[0].method").ok());
  EXPECT_EQ(NestedArgument(Status(), "constraints[0].method").field(), "");
  // Other codes keep their code.
  EXPECT_EQ(NestedArgument(Status(StatusCode::kResourceExhausted, "m", "/count"), "options").code(),
            StatusCode::kResourceExhausted);
}

TEST(ArgumentPath, PointerSpellingRoundTripsNestedFields) {
  EXPECT_EQ(ArgumentPointer(""), "");
  EXPECT_EQ(ArgumentPointer("horizon"), "/horizon");
  EXPECT_EQ(ArgumentPointer("constraints[0].method.grid.margin"), "/constraints/0/method/grid/margin");
  EXPECT_EQ(ArgumentPointer("input_upper[1]"), "/input_upper/1");
  for (const char* pointer : {"/system/A", "/layers/0/weights/1/2", "/method/bandwidth", "/a"}) {
    EXPECT_EQ(ArgumentPointer(NestedArgument(Status::Invalid(pointer, "m"), "").field()), pointer);
  }
}

}  // namespace
}  // namespace drc
