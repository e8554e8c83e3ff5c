#include "fuzz/seed_corpus.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"
#include "fuzz/expression_contract.h"
#include "fuzz/frame_contract.h"
#include "fuzz/http_contract.h"
#include "fuzz/idl_codec_contract.h"
#include "fuzz/json_decoder_contract.h"
#include "fuzz/worker_message_contract.h"

namespace drc::fuzz {
namespace {

Status Check(std::string_view target, const std::string& input) {
  if (target == "expression") return CheckExpressionContract(input);
  if (target == "json_decoders") return CheckJsonDecoderContract(input);
  if (target == "idl_codec") return CheckIdlCodecContract(input);
  if (target == "frame") return CheckFrameContract(input);
  if (target == "worker_message") return CheckWorkerMessageContract(input);
  return CheckHttpContract(input);
}

// The seeds start the fuzzers from inputs that keep the contract; this is
// also the contract checked on every example request.
TEST(SeedCorpusTest, EveryTargetHasSeedsThatKeepItsContract) {
  for (std::string_view target : kFuzzTargets) {
    StatusOr<SeedCorpus> corpus = BuildSeedCorpus(target, DRC_SOURCE_DIR "/examples");
    ASSERT_TRUE(corpus.ok()) << target << ": " << corpus.status().ToString();
    EXPECT_GE(corpus->inputs.size(), 5u) << target;
    for (const std::string& input : corpus->inputs) EXPECT_THAT(Check(target, input), HoldsContract()) << target;
  }
}

TEST(SeedCorpusTest, UnknownTargetsAndMissingExamplesFail) {
  EXPECT_EQ(BuildSeedCorpus("nope", DRC_SOURCE_DIR "/examples").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildSeedCorpus("frame", DRC_SOURCE_DIR "/no-such-dir").status().code(), StatusCode::kNotFound);
}

TEST(SeedCorpusTest, DictionaryQuotesAndEscapes) {
  EXPECT_EQ(DictionaryText({"a\"b", "c\\d", std::string("\n\x01", 2), "\xff"}),
            "\"a\\\"b\"\n\"c\\\\d\"\n\"\\x0A\\x01\"\n\"\\xFF\"\n");
}

}  // namespace
}  // namespace drc::fuzz
