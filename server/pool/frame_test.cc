#include "server/pool/frame.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::pool {
namespace {

using ::testing::HasSubstr;

// Both ends of a stream socketpair, closed at the end of the test.
struct SocketPair {
  SocketPair() { EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds), 0); }
  ~SocketPair() {
    CloseWriter();
    if (fds[0] >= 0) ::close(fds[0]);
  }
  void CloseWriter() {
    if (fds[1] >= 0) ::close(fds[1]);
    fds[1] = -1;
  }
  int reader() const { return fds[0]; }
  int writer() const { return fds[1]; }
  int fds[2] = {-1, -1};
};

void WriteBytes(int fd, const std::string& bytes) {
  ASSERT_EQ(::write(fd, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
}

std::string LittleEndian32(std::uint32_t value) {
  std::string out(4, '\0');
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = static_cast<char>((value >> (8 * i)) & 0xFF);
  return out;
}

TEST(FrameTest, JobRoundTripKeepsIdDeadlineAndBinaryPayload) {
  SocketPair pipe;
  Frame job;
  job.kind = FrameKind::kJob;
  job.job_id = 0x0123456789ABCDEFULL;
  const auto deadline = Clock::now() + std::chrono::seconds(3);
  job.deadline_ns = ToMonotonicNs(deadline);
  job.payload = std::string("{\"a\":1}\0tail", 12);
  ASSERT_TRUE(WriteFrame(pipe.writer(), job).ok());
  StatusOr<Frame> read = ReadFrame(pipe.reader());
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->kind, FrameKind::kJob);
  EXPECT_EQ(read->job_id, job.job_id);
  EXPECT_EQ(FromMonotonicNs(read->deadline_ns), deadline);
  EXPECT_EQ(read->payload, job.payload);
  EXPECT_TRUE(read->status.ok());
}

TEST(FrameTest, ReplyRoundTripKeepsStatusAndPayload) {
  SocketPair pipe;
  Frame reply;
  reply.kind = FrameKind::kReply;
  reply.job_id = 7;
  reply.status = Status(StatusCode::kInvalidArgument, "bad horizon", "/horizon");
  reply.payload = "details";
  ASSERT_TRUE(WriteFrame(pipe.writer(), reply).ok());
  StatusOr<Frame> read = ReadFrame(pipe.reader());
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->kind, FrameKind::kReply);
  EXPECT_EQ(read->status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(read->status.message(), "bad horizon");
  EXPECT_EQ(read->status.field(), "/horizon");
  EXPECT_EQ(read->payload, "details");
  EXPECT_EQ(read->deadline_ns, kNoDeadlineNs);
}

TEST(FrameTest, EmptyPayloadAndNoDeadlineRoundTrip) {
  SocketPair pipe;
  Frame hello;
  hello.kind = FrameKind::kHello;
  ASSERT_TRUE(WriteFrame(pipe.writer(), hello).ok());
  StatusOr<Frame> read = ReadFrame(pipe.reader());
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->kind, FrameKind::kHello);
  EXPECT_TRUE(read->payload.empty());
  EXPECT_EQ(FromMonotonicNs(read->deadline_ns), kNoDeadline);
}

TEST(FrameTest, LargePayloadCrossesTheSocketBufferWithAReaderThread) {
  SocketPair pipe;
  Frame job;
  job.payload.assign(8u << 20, 'q');  // far beyond the socket buffer: partial writes
  std::thread reader([&] {
    StatusOr<Frame> read = ReadFrame(pipe.reader());
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    EXPECT_EQ(read->payload.size(), job.payload.size());
  });
  EXPECT_TRUE(WriteFrame(pipe.writer(), job).ok());
  reader.join();
}

TEST(FrameTest, CleanEndOfStreamIsUnavailable) {
  SocketPair pipe;
  pipe.CloseWriter();
  StatusOr<std::string> read = ReadRawFrame(pipe.reader());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(read.status().message(), HasSubstr("end of stream"));
}

TEST(FrameTest, StreamEndingInsideTheLengthIsTruncated) {
  SocketPair pipe;
  WriteBytes(pipe.writer(), std::string("\x05\x00", 2));
  pipe.CloseWriter();
  StatusOr<std::string> read = ReadRawFrame(pipe.reader());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInternal);
  EXPECT_THAT(read.status().message(), HasSubstr("truncated"));
}

TEST(FrameTest, StreamEndingInsideTheBodyIsTruncated) {
  SocketPair pipe;
  WriteBytes(pipe.writer(), LittleEndian32(100) + std::string(10, 'a'));
  pipe.CloseWriter();
  StatusOr<std::string> read = ReadRawFrame(pipe.reader());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInternal);
  EXPECT_THAT(read.status().message(), HasSubstr("10 of 100"));
}

TEST(FrameTest, OversizedLengthIsRefusedWithoutReadingTheBody) {
  SocketPair pipe;
  WriteBytes(pipe.writer(), LittleEndian32(0xFFFFFFFFu));
  StatusOr<std::string> read = ReadRawFrame(pipe.reader());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kResourceExhausted);

  WriteBytes(pipe.writer(), LittleEndian32(11) + std::string(11, 'b'));
  StatusOr<std::string> small_limit = ReadRawFrame(pipe.reader(), /*max_bytes=*/10);
  ASSERT_FALSE(small_limit.ok());
  EXPECT_EQ(small_limit.status().code(), StatusCode::kResourceExhausted);
}

TEST(FrameTest, WriterRefusesOversizedBodyAndWritesNothing) {
  SocketPair pipe;
  const Status status = WriteRawFrame(pipe.writer(), std::string(11, 'c'), /*max_bytes=*/10);
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  ASSERT_EQ(::fcntl(pipe.reader(), F_SETFL, O_NONBLOCK), 0);
  char byte = 0;
  EXPECT_EQ(::read(pipe.reader(), &byte, 1), -1);  // nothing was written
}

TEST(FrameTest, WritingToAClosedPeerIsUnavailableNotSigpipe) {
  SocketPair pipe;
  ::close(pipe.fds[0]);
  pipe.fds[0] = -1;
  Frame frame;
  frame.payload = "x";
  const Status status = WriteFrame(pipe.writer(), frame);
  EXPECT_EQ(status.code(), StatusCode::kUnavailable) << status.ToString();
}

TEST(FrameTest, ReadDeadlineOnNonBlockingSocket) {
  SocketPair pipe;
  ASSERT_EQ(::fcntl(pipe.reader(), F_SETFL, O_NONBLOCK), 0);
  const auto start = Clock::now();
  StatusOr<Frame> read = ReadFrame(pipe.reader(), start + std::chrono::milliseconds(50));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_GE(Clock::now() - start, std::chrono::milliseconds(45));
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(5));
}

TEST(FrameTest, PipesWorkToo) {
  int fds[2];
  ASSERT_EQ(::pipe2(fds, O_CLOEXEC), 0);
  Frame frame;
  frame.payload = "through a pipe";
  EXPECT_TRUE(WriteFrame(fds[1], frame).ok());
  StatusOr<Frame> read = ReadFrame(fds[0]);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->payload, "through a pipe");
  ::close(fds[0]);
  ::close(fds[1]);
}

TEST(FrameTest, MalformedBodiesAreRejected) {
  Frame frame;
  frame.kind = FrameKind::kReply;
  frame.status = Status(StatusCode::kInternal, "message", "field");
  frame.payload = "p";
  const std::string good = EncodeFrame(frame);
  ASSERT_TRUE(DecodeFrame(good).ok());

  EXPECT_EQ(DecodeFrame(good.substr(0, kFrameHeaderBytes - 1)).status().code(), StatusCode::kInternal);
  std::string bad_version = good;
  bad_version[0] = 9;
  EXPECT_THAT(DecodeFrame(bad_version).status().message(), HasSubstr("version"));
  std::string bad_kind = good;
  bad_kind[1] = 0;
  EXPECT_THAT(DecodeFrame(bad_kind).status().message(), HasSubstr("kind"));
  std::string bad_code = good;
  bad_code[4] = 99;
  EXPECT_THAT(DecodeFrame(bad_code).status().message(), HasSubstr("status code"));
  std::string overrun = good;
  overrun[24] = static_cast<char>(0xFF);
  EXPECT_THAT(DecodeFrame(overrun).status().message(), HasSubstr("overruns"));
  // Every prefix of a valid body decodes or fails cleanly.
  for (std::size_t size = 0; size <= good.size(); ++size) (void)DecodeFrame(good.substr(0, size));
}

}  // namespace
}  // namespace drc::pool
