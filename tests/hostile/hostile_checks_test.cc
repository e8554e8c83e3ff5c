// The rules and the generator of the hostile suite, on synthetic answers:
// a rule that cannot fail would make the suite pass against any daemon.
#include "tests/hostile/hostile_checks.h"

#include <gtest/gtest.h>

#include <set>

#include "tests/hostile/hostile_mutations.h"

namespace drc::hostile {
namespace {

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
  EXPECT_EQ(ExpectProblem({422}, FieldRule::kExact, "/a/b")(Problem(422, "/a/b")), "");
  EXPECT_NE(ExpectProblem({422}, FieldRule::kExact, "/a/b")(Problem(422, "/a")), "");
  EXPECT_EQ(ExpectProblem({422}, FieldRule::kUnder, "/a")(Problem(422, "/a/0")), "");
  EXPECT_NE(ExpectProblem({422}, FieldRule::kUnder, "/a")(Problem(422, "/ab")), "");
  const nlohmann::json document = {{"x", {1, 2}}};
  EXPECT_EQ(ExpectProblem({422}, FieldRule::kInDocument, "", document)(Problem(422, "/x/1")), "");
  EXPECT_EQ(ExpectProblem({422}, FieldRule::kInDocument, "", document)(Problem(422, "/missing")), "");
  EXPECT_NE(ExpectProblem({422}, FieldRule::kInDocument, "", document)(Problem(422, "/y/0")), "");
}

TEST(HostileChecks, ProblemStatusAndMediaType) {
  EXPECT_NE(ExpectProblem({}, FieldRule::kAny)(Problem(500, "")), "");  // never a 5xx
  EXPECT_NE(ExpectProblem({400}, FieldRule::kAny)(Problem(422, "")), "");
  EXPECT_NE(ExpectProblem({414}, FieldRule::kAny)(Answer(414, "", "")), "");  // no problem body
  RawResponse mismatched = Problem(422, "");
  mismatched.status = 400;  // the body says 422
  EXPECT_NE(ExpectProblem({}, FieldRule::kAny)(mismatched), "");
  EXPECT_NE(ExpectProblem({405}, FieldRule::kAny, "", nullptr, {"Allow"})(Problem(405, "")), "");
}

TEST(HostileChecks, SuccessHasNoNullUnlessASolveFailed) {
  EXPECT_EQ(CheckSuccess(Answer(200, "application/json", R"({"epsilon": 1.5})")), "");
  EXPECT_NE(CheckSuccess(Answer(200, "application/json", R"({"epsilon": null})")), "");
  EXPECT_EQ(CheckSuccess(Answer(200, "application/json", R"({"status": "numerical_error", "objective": null})")), "");
  EXPECT_NE(CheckSuccess(Answer(200, "application/json", R"({"status": "optimal", "objective": null})")), "");
  EXPECT_NE(CheckSuccess(Answer(500, "application/json", "{}")), "");
  EXPECT_NE(SuccessOr(ExpectProblem({422}, FieldRule::kAny))(Problem(500, "")), "");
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
