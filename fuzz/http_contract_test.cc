#include "fuzz/http_contract.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"

namespace drc::fuzz {
namespace {

const std::string kToken = "authorization: Bearer " + std::string(kFuzzToken) + "\n";

TEST(HttpContractTest, HoldsForValidRequestsToEveryRoute) {
  EXPECT_THAT(CheckHttpContract(HttpJsonInput("POST", "/v1/controllers/c-1/step", R"({"x": [1, 2]})")),
              HoldsContract());
  EXPECT_THAT(CheckHttpContract(HttpJsonInput("POST", "/v1/controllers/c-1/reset", R"({"initial_state": [0]})")),
              HoldsContract());
  EXPECT_THAT(CheckHttpContract("GET /v1/controllers\n" + kToken + "\n"), HoldsContract());
  EXPECT_THAT(CheckHttpContract("GET /healthz\n\n"), HoldsContract());
}

TEST(HttpContractTest, HoldsForRefusals) {
  for (const std::string& input :
       {HttpJsonInput("POST", "/v1/tighten", "[]"), HttpJsonInput("POST", "/v1/tighten", "{"),
        HttpJsonInput("PATCH", "/v1/tighten", "{}"), HttpJsonInput("POST", "/v1/tighten", std::string(5000, ' ')),
        std::string("POST /v1/tighten\ncontent-type: application/json\n\n{}"),
        std::string("POST /v1/tighten\nauthorization: Bearer nope\ncontent-type: application/json\n\n{}"),
        "POST /v1/tighten\n" + kToken + "content-type: text/json\n\n{}", std::string("TRACE / HTTP/1.1\n\n"),
        "GET /v1/controllers/\xff\n" + kToken + "x-request-id: a b\n\n", std::string("\n\n")}) {
    EXPECT_THAT(CheckHttpContract(input), HoldsContract()) << input;
  }
}

TEST(HttpContractTest, HoldsForMetricsAfterOddRequests) {
  EXPECT_THAT(CheckHttpContract("G\"E\\T /a\nx: y\n\n\n--next--\nPOST /v1/mmd\n\n{}\n--next--\nGET /metrics\n\n"),
              HoldsContract());
}

TEST(HttpContractTest, APathWhoseEscapedFormSpellsTheTokenIsNotALeak) {
  // A form feed before "uzz-token": the 404's detail quotes the path
  // JSON-escaped, "\fuzz-token", which spells the token without showing it
  // (a fuzzer's finding, fuzz/regressions/http_application/).
  EXPECT_THAT(CheckHttpContract("GET /v1/openap" + std::string(23, '\f') + "uzz-token\n\n"), HoldsContract());
  // The same in a method (no space before the form feeds).
  EXPECT_THAT(CheckHttpContract("GE\xb3\xfep" + std::string(12, '\f') + "uzz-token /v1/x\n\n"), HoldsContract());
}

TEST(HttpContractTest, AContentTypeWhoseEscapedFormSpellsTheTokenIsNotALeak) {
  // The 415's detail quotes the Content-Type JSON-escaped: 0x0f reads
  // "\u000f", a form feed "\f", and either before "uzz-token" spells the
  // token (a fuzzer's finding, fuzz/regressions/http_application/).
  for (const char control : {'\x0f', '\f', '\x1f'}) {
    const std::string input = "POST /v1/controllers\n" + kToken + "content-type: text/" + std::string(1, control) +
                              "uzz-token\n\n{}";
    EXPECT_THAT(CheckHttpContract(input), HoldsContract()) << static_cast<int>(control);
  }
}

}  // namespace
}  // namespace drc::fuzz
