// The rules and the generator of the hostile suite, on synthetic answers:
// a rule that cannot fail would make the suite pass against any daemon.
#include "tests/hostile/hostile_checks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "fuzz/contract_matchers.h"
#include "tests/hostile/hostile_mutations.h"

namespace drc::hostile {
namespace {

using ::drc::fuzz::HoldsContract;
using ::testing::Not;

RawResponse Answer(int status, std::string content_type, std::string body) {
  RawResponse response;
  response.status = status;
  response.headers = {{"Content-Type", std::move(content_type)}};
  response.body = std::move(body);
  return response;
}

RawResponse Problem(int status, const std::string& field) {
  return Answer(status, "application/problem+json",
                R"({"type":"urn:drc:problem:invalid-argument","title":"t","status":)" + std::to_string(status) +
                    R"(,"field":")" + field + R"("})");
}

TEST(HostileChecks, ProblemFieldRules) {
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kExact, "/a/b")(Problem(422, "/a/b")), HoldsContract());
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kExact, "/a/b")(Problem(422, "/a")), Not(HoldsContract()));
  const Status wrong_field = ExpectProblem({422}, FieldRule::kExact, "/a/b")(Problem(422, "/a"));
  EXPECT_EQ(wrong_field.code(), StatusCode::kInternal);
  EXPECT_EQ(wrong_field.field(), "/a");
  EXPECT_EQ(wrong_field.message().rfind("contract broken: field /a, expected /a/b", 0), 0u) << wrong_field.message();
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kUnder, "/a")(Problem(422, "/a/0")), HoldsContract());
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kUnder, "/a")(Problem(422, "/ab")), Not(HoldsContract()));
  const nlohmann::json document = {{"x", {1, 2}}};
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kInDocument, "", document)(Problem(422, "/x/1")), HoldsContract());
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kInDocument, "", document)(Problem(422, "/missing")), HoldsContract());
  EXPECT_THAT(ExpectProblem({422}, FieldRule::kInDocument, "", document)(Problem(422, "/y/0")), Not(HoldsContract()));
}

TEST(HostileChecks, ProblemStatusAndMediaType) {
  EXPECT_THAT(ExpectProblem({}, FieldRule::kAny)(Problem(500, "")), Not(HoldsContract()));  // never a 5xx
  EXPECT_THAT(ExpectProblem({400}, FieldRule::kAny)(Problem(422, "")), Not(HoldsContract()));
  EXPECT_THAT(ExpectProblem({414}, FieldRule::kAny)(Answer(414, "", "")), Not(HoldsContract()));  // no problem body
  RawResponse mismatched = Problem(422, "");
  mismatched.status = 400;  // the body says 422
  EXPECT_THAT(ExpectProblem({}, FieldRule::kAny)(mismatched), Not(HoldsContract()));
  EXPECT_THAT(ExpectProblem({405}, FieldRule::kAny, "", nullptr, {"Allow"})(Problem(405, "")), Not(HoldsContract()));
}

TEST(HostileChecks, SuccessHasNoNullUnlessASolveFailed) {
  EXPECT_THAT(CheckSuccess(Answer(200, "application/json", R"({"epsilon": 1.5})")), HoldsContract());
  EXPECT_THAT(CheckSuccess(Answer(200, "application/json", R"({"epsilon": null})")), Not(HoldsContract()));
  EXPECT_THAT(CheckSuccess(Answer(200, "application/json", R"({"status": "numerical_error", "objective": null})")),
              HoldsContract());
  EXPECT_THAT(CheckSuccess(Answer(200, "application/json", R"({"status": "optimal", "objective": null})")),
              Not(HoldsContract()));
  EXPECT_THAT(CheckSuccess(Answer(500, "application/json", "{}")), Not(HoldsContract()));
  EXPECT_THAT(SuccessOr(ExpectProblem({422}, FieldRule::kAny))(Problem(500, "")), Not(HoldsContract()));
}

TEST(HostileMutations, EveryFieldGetsEveryWrongTypeOnce) {
  std::vector<HostileCase> cases;
  std::set<std::string> seen;
  AddMutationCases({"tiny", "/v1/radius", {{"n", 3}, {"shift", {{"train", {{1.0}}}}}}}, &seen, &cases);
  std::set<std::string> names;
  for (const HostileCase& c : cases) names.insert(c.name);
  for (const char* expected : {"tiny /n = null", "tiny /n = a string", "tiny /n = 1e999", "tiny /n removed",
                               "tiny /shift = {}", "tiny /shift/train/0/0 = an object", "tiny /shift/zz_unknown added",
                               "tiny /zz_unknown added", "tiny /n twice"}) {
    EXPECT_EQ(names.count(expected), 1u) << expected;
  }
  EXPECT_EQ(names.size(), cases.size()) << "a case was generated twice";
  // The same example again adds nothing: every mutation is already there.
  const size_t before = cases.size();
  AddMutationCases({"again", "/v1/radius", {{"n", 3}, {"shift", {{"train", {{1.0}}}}}}}, &seen, &cases);
  EXPECT_LE(cases.size(), before + 1);  // only the duplicate-key case is by body
  // 1e999 is written as such, not as null.
  for (const HostileCase& c : cases) {
    if (c.name == "tiny /n = 1e999") {
      EXPECT_NE(c.request.find("\"n\":1e999"), std::string::npos) << c.request;
    }
  }
}

}  // namespace
}  // namespace drc::hostile
