#include "fuzz/frame_contract.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"
#include "server/pool/frame.h"

namespace drc::fuzz {
namespace {

std::string Prefixed(const std::string& body) {
  std::string framed(4, '\0');
  for (int i = 0; i < 4; ++i) framed[i] = static_cast<char>((body.size() >> (8 * i)) & 0xFF);
  return framed + body;
}

pool::Frame Reply() {
  pool::Frame reply;
  reply.kind = pool::FrameKind::kReply;
  reply.job_id = 5;
  reply.status = Status::Invalid("/x", "bad");
  reply.payload = std::string("{\0}", 3);
  return reply;
}

TEST(FrameContractTest, HoldsForBodiesAndStreamsOfValidFrames) {
  const std::string body = pool::EncodeFrame(Reply());
  EXPECT_THAT(CheckFrameContract(body), HoldsContract());
  EXPECT_THAT(CheckFrameContract(Prefixed(body) + Prefixed(body)), HoldsContract());
}

TEST(FrameContractTest, HoldsForTruncatedAndOversizedStreams) {
  const std::string stream = Prefixed(pool::EncodeFrame(Reply()));
  for (size_t cut = 0; cut < stream.size(); ++cut) {
    EXPECT_THAT(CheckFrameContract(stream.substr(0, cut)), HoldsContract()) << cut;
  }
  EXPECT_THAT(CheckFrameContract(Prefixed(std::string(kFuzzFrameLimitBytes + 1, 'x'))), HoldsContract());
}

TEST(FrameContractTest, HoldsForMalformedBodies) {
  std::string body = pool::EncodeFrame(Reply());
  body[0] = 9;  // version
  EXPECT_THAT(CheckFrameContract(body), HoldsContract());
  body = pool::EncodeFrame(Reply());
  body[24] = static_cast<char>(0xFF);  // message length past the end
  EXPECT_THAT(CheckFrameContract(body), HoldsContract());
  body = pool::EncodeFrame(Reply());
  body[4] = 0;  // status ok: the status text is dropped
  EXPECT_THAT(CheckFrameContract(body), HoldsContract());
}

}  // namespace
}  // namespace drc::fuzz
