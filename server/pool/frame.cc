#include "server/pool/frame.h"

#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <cerrno>

namespace drc::pool {
namespace {

constexpr std::size_t kLengthPrefixBytes = 4;
constexpr std::uint32_t kLastStatusCode = static_cast<std::uint32_t>(StatusCode::kAborted);

void PutLittleEndian(char* out, std::uint64_t value, std::size_t bytes) {
  for (std::size_t i = 0; i < bytes; ++i) out[i] = static_cast<char>((value >> (8 * i)) & 0xFF);
}

std::uint64_t GetLittleEndian(const char* in, std::size_t bytes) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < bytes; ++i) value |= std::uint64_t{static_cast<unsigned char>(in[i])} << (8 * i);
  return value;
}

// Writes every byte of `parts`, retrying partial writes and EINTR. sendmsg
// with MSG_NOSIGNAL keeps a closed peer from raising SIGPIPE; descriptors
// that are not sockets (pipes, in tests) fall back to writev.
Status WriteAll(int fd, std::array<iovec, 2> parts, Clock::time_point deadline) {
  iovec* pending = parts.data();
  int pending_count = static_cast<int>(parts.size());
  bool is_socket = true;
  while (pending_count > 0) {
    if (pending->iov_len == 0) {
      ++pending;
      --pending_count;
      continue;
    }
    ssize_t written = -1;
    if (is_socket) {
      msghdr message{};
      message.msg_iov = pending;
      message.msg_iovlen = static_cast<std::size_t>(pending_count);
      written = ::sendmsg(fd, &message, MSG_NOSIGNAL);
      if (written < 0 && errno == ENOTSOCK) {
        is_socket = false;
        continue;
      }
    } else {
      written = ::writev(fd, pending, pending_count);
    }
    if (written < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err == EAGAIN || err == EWOULDBLOCK) {
        DRC_RETURN_IF_ERROR(WaitForFd(fd, POLLOUT, deadline, "writing a frame"));
        continue;
      }
      if (err == EPIPE || err == ECONNRESET) {
        return Status(StatusCode::kUnavailable, "peer closed the stream: " + ErrnoText(err));
      }
      return Status(StatusCode::kInternal, "write failed: " + ErrnoText(err));
    }
    auto remaining = static_cast<std::size_t>(written);
    while (pending_count > 0 && remaining >= pending->iov_len) {
      remaining -= pending->iov_len;
      ++pending;
      --pending_count;
    }
    if (pending_count > 0) {
      pending->iov_base = static_cast<char*>(pending->iov_base) + remaining;
      pending->iov_len -= remaining;
    }
  }
  return Status();
}

// Reads up to `size` bytes into `out`, stopping early only at end of stream;
// `*got` says how many arrived. ECONNRESET counts as end of stream: for the
// reader, a peer that died is a peer that closed.
Status ReadUpTo(int fd, char* out, std::size_t size, std::size_t* got, Clock::time_point deadline) {
  *got = 0;
  while (*got < size) {
    const ssize_t count = ::read(fd, out + *got, size - *got);
    if (count > 0) {
      *got += static_cast<std::size_t>(count);
      continue;
    }
    if (count == 0) return Status();
    const int err = errno;
    if (err == EINTR) continue;
    if (err == EAGAIN || err == EWOULDBLOCK) {
      DRC_RETURN_IF_ERROR(WaitForFd(fd, POLLIN, deadline, "reading a frame"));
      continue;
    }
    if (err == ECONNRESET) return Status();
    return Status(StatusCode::kInternal, "read failed: " + ErrnoText(err));
  }
  return Status();
}

}  // namespace

std::int64_t ToMonotonicNs(Clock::time_point t) {
  if (t == kNoDeadline) return kNoDeadlineNs;
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

Clock::time_point FromMonotonicNs(std::int64_t ns) {
  if (ns == kNoDeadlineNs) return kNoDeadline;
  return Clock::time_point(std::chrono::duration_cast<Clock::duration>(std::chrono::nanoseconds(ns)));
}

std::string EncodeFrame(const Frame& frame) {
  const std::string& message = frame.status.message();
  const std::string& field = frame.status.field();
  std::string body(kFrameHeaderBytes, '\0');
  body.reserve(kFrameHeaderBytes + message.size() + field.size() + frame.payload.size());
  PutLittleEndian(&body[0], kFrameVersion, 1);
  PutLittleEndian(&body[1], static_cast<std::uint8_t>(frame.kind), 1);
  PutLittleEndian(&body[4], static_cast<std::uint32_t>(frame.status.code()), 4);
  PutLittleEndian(&body[8], frame.job_id, 8);
  PutLittleEndian(&body[16], static_cast<std::uint64_t>(frame.deadline_ns), 8);
  PutLittleEndian(&body[24], message.size(), 4);
  PutLittleEndian(&body[28], field.size(), 4);
  body += message;
  body += field;
  body += frame.payload;
  return body;
}

StatusOr<Frame> DecodeFrame(std::string_view body) {
  auto malformed = [](const std::string& why) { return Status(StatusCode::kInternal, "malformed frame: " + why); };
  if (body.size() < kFrameHeaderBytes) {
    return malformed("body of " + std::to_string(body.size()) + " bytes is shorter than the " +
                     std::to_string(kFrameHeaderBytes) + "-byte header");
  }
  const char* header = body.data();
  const auto version = GetLittleEndian(header, 1);
  if (version != kFrameVersion) return malformed("unknown version " + std::to_string(version));
  const auto kind = GetLittleEndian(header + 1, 1);
  if (kind < static_cast<std::uint8_t>(FrameKind::kHello) || kind > static_cast<std::uint8_t>(FrameKind::kReply)) {
    return malformed("unknown kind " + std::to_string(kind));
  }
  const auto code = GetLittleEndian(header + 4, 4);
  if (code > kLastStatusCode) return malformed("unknown status code " + std::to_string(code));
  const auto message_size = GetLittleEndian(header + 24, 4);
  const auto field_size = GetLittleEndian(header + 28, 4);
  if (message_size + field_size > body.size() - kFrameHeaderBytes) {
    return malformed("status text of " + std::to_string(message_size + field_size) + " bytes overruns the body");
  }
  Frame frame;
  frame.kind = static_cast<FrameKind>(kind);
  frame.job_id = GetLittleEndian(header + 8, 8);
  frame.deadline_ns = static_cast<std::int64_t>(GetLittleEndian(header + 16, 8));
  const std::string_view rest = body.substr(kFrameHeaderBytes);
  if (code != 0) {
    frame.status = Status(static_cast<StatusCode>(code), std::string(rest.substr(0, message_size)),
                          std::string(rest.substr(message_size, field_size)));
  }
  frame.payload.assign(rest.substr(message_size + field_size));
  return frame;
}

Status WriteRawFrame(int fd, std::string_view body, std::size_t max_bytes, Clock::time_point deadline) {
  // The prefix is 32 bits, whatever limit the caller asks for.
  if (body.size() > max_bytes || body.size() > UINT32_MAX) {
    return Status(StatusCode::kResourceExhausted, "frame of " + std::to_string(body.size()) +
                                                      " bytes exceeds the limit of " + std::to_string(max_bytes));
  }
  char prefix[kLengthPrefixBytes];
  PutLittleEndian(prefix, body.size(), kLengthPrefixBytes);
  return WriteAll(fd,
                  {iovec{prefix, kLengthPrefixBytes}, iovec{const_cast<char*>(body.data()), body.size()}},
                  deadline);
}

StatusOr<std::string> ReadRawFrame(int fd, std::size_t max_bytes, Clock::time_point deadline) {
  char prefix[kLengthPrefixBytes];
  std::size_t got = 0;
  DRC_RETURN_IF_ERROR(ReadUpTo(fd, prefix, kLengthPrefixBytes, &got, deadline));
  if (got == 0) return Status(StatusCode::kUnavailable, "end of stream");
  if (got < kLengthPrefixBytes) {
    return Status(StatusCode::kInternal, "truncated frame: stream ended inside the length prefix");
  }
  const std::uint64_t size = GetLittleEndian(prefix, kLengthPrefixBytes);
  if (size > max_bytes) {
    return Status(StatusCode::kResourceExhausted, "frame of " + std::to_string(size) +
                                                      " bytes exceeds the limit of " + std::to_string(max_bytes));
  }
  std::string body(static_cast<std::size_t>(size), '\0');
  DRC_RETURN_IF_ERROR(ReadUpTo(fd, body.data(), body.size(), &got, deadline));
  if (got < body.size()) {
    return Status(StatusCode::kInternal, "truncated frame: stream ended after " + std::to_string(got) + " of " +
                                             std::to_string(body.size()) + " body bytes");
  }
  return body;
}

Status WriteFrame(int fd, const Frame& frame, Clock::time_point deadline) {
  return WriteRawFrame(fd, EncodeFrame(frame), kMaxFrameBytes, deadline);
}

StatusOr<Frame> ReadFrame(int fd, Clock::time_point deadline) {
  StatusOr<std::string> body = ReadRawFrame(fd, kMaxFrameBytes, deadline);
  if (!body.ok()) return body.status();
  return DecodeFrame(*body);
}

}  // namespace drc::pool
