#include "fuzz/json_decoder_contract.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "fuzz/contract_matchers.h"

namespace drc::fuzz {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;
using ::testing::Not;

std::vector<std::string> Accepting(const std::string& text) {
  std::vector<std::string> accepted;
  EXPECT_THAT(CheckJsonDecoderContract(text, &accepted), HoldsContract()) << text;
  return accepted;
}

TEST(JsonDecoderContractTest, EachRequestShapeIsAcceptedByItsDecoderOnly) {
  EXPECT_THAT(Accepting(R"({"constraint": {"type": "linear", "a": [0, 1], "b": 3}, "scenarios": [[0.1, 0.2]],
                           "method": {"name": "scenario"}, "points": [[0, 0]]})"),
              ElementsAre("tighten request"));
  EXPECT_THAT(Accepting(R"({"x": [10, 0]})"), ElementsAre("step request"));
  EXPECT_THAT(Accepting(R"({"initial_state": [0.5]})"), ElementsAre("reset request"));
}

TEST(JsonDecoderContractTest, HoldsForEveryEncodedResponse) {
  api::StepResponse step;
  step.u = {-1.5};
  step.v = {-1.2};
  step.nominal_state = {1, 0};
  step.predicted_nominal = {{1, 0}, {0.5, 0}};
  step.status = "optimal";
  step.objective = std::nan("");
  EXPECT_THAT(Accepting(api::Encode(step).dump()), ElementsAre("step response"));
  EXPECT_THAT(Accepting(api::Encode(api::ExperimentList{}).dump()), Not(IsEmpty()));
}

TEST(JsonDecoderContractTest, HoldsForDocumentsNoDecoderAccepts) {
  for (const char* text : {"[]", "null", "42", "{\"x\": [[1]]}", "{\"x\": [1], \"x\": [2]}", "{\"x\": 1e999}",
                           "{", "", "\"\\ud800\""}) {
    EXPECT_THAT(Accepting(text), IsEmpty()) << text;
  }
}

}  // namespace
}  // namespace drc::fuzz
