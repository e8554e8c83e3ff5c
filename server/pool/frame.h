#pragma once

// The wire between drcd and its solver workers: one stream socket per
// worker carrying length-prefixed frames, strictly request/reply (the
// daemon writes one job, the worker writes one reply, and so on).
//
// A frame on the stream is
//
//   u32 body_length (little-endian)   followed by body_length bytes of body
//
// and a body is a fixed 32-byte header (all integers little-endian)
//
//   offset  0  u8   version (kFrameVersion)
//   offset  1  u8   kind (FrameKind)
//   offset  2  u16  reserved, 0
//   offset  4  u32  status code (StatusCode; replies only, 0 otherwise)
//   offset  8  u64  job id (0 in a hello)
//   offset 16  i64  deadline: absolute CLOCK_MONOTONIC nanoseconds, or
//                   INT64_MAX for none (jobs only; INT64_MAX otherwise)
//   offset 24  u32  status message length M
//   offset 28  u32  status field length F
//
// followed by M bytes of status message, F bytes of status field (a JSON
// pointer) and the payload, which is the rest of the body. The deadline is
// absolute rather than "ms remaining" because both ends read the same
// system-wide monotonic clock, so the time a frame spends in the socket does
// not stretch it. The pool never looks inside payloads.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "server/pool/posix_util.h"
#include "common/status.h"

namespace drc::pool {

/// The largest body a frame may carry (64 MiB), in bytes. Larger frames are
/// refused by both the writer (before writing anything) and the reader.
inline constexpr std::size_t kMaxFrameBytes = std::size_t{64} << 20;

/// Bytes of the fixed body header; a job's payload may be at most
/// kMaxFrameBytes - kFrameHeaderBytes bytes.
inline constexpr std::size_t kFrameHeaderBytes = 32;

/// The body layout version written and accepted.
inline constexpr std::uint8_t kFrameVersion = 1;

/// The deadline field's "no deadline" value.
inline constexpr std::int64_t kNoDeadlineNs = INT64_MAX;

/// What a frame is.
enum class FrameKind : std::uint8_t {
  kHello = 1,  ///< Worker -> daemon, once at start: "I run the loop".
  kJob = 2,    ///< Daemon -> worker: a payload to handle by `deadline_ns`.
  kReply = 3,  ///< Worker -> daemon: the handler's Status and payload.
};

/// One decoded frame. Plain value type.
struct Frame {
  FrameKind kind = FrameKind::kJob;
  /// The pool's job id; a reply echoes its job's id.
  std::uint64_t job_id = 0;
  /// Absolute CLOCK_MONOTONIC ns (see ToMonotonicNs), or kNoDeadlineNs.
  std::int64_t deadline_ns = kNoDeadlineNs;
  /// The handler's verdict (replies only; ok otherwise).
  Status status;
  /// Opaque bytes (the daemon's JSON); may contain NULs.
  std::string payload;
};

/// `t` as the deadline field: nanoseconds of CLOCK_MONOTONIC, with
/// kNoDeadline mapped to kNoDeadlineNs.
std::int64_t ToMonotonicNs(Clock::time_point t);
/// Inverse of ToMonotonicNs.
Clock::time_point FromMonotonicNs(std::int64_t ns);

/// The body bytes of `frame` (without the length prefix). Throws only
/// std::bad_alloc.
std::string EncodeFrame(const Frame& frame);

/// Parses a body. kInternal ("malformed frame: ...") for a short header, an
/// unknown version, kind or status code, or lengths that overrun the body.
StatusOr<Frame> DecodeFrame(std::string_view body);

/// Writes `body` with its length prefix, all of it: partial writes and EINTR
/// are retried. kResourceExhausted (nothing written) when `body` exceeds
/// `max_bytes`; kUnavailable when the peer has closed (EPIPE/ECONNRESET; no
/// SIGPIPE is raised on sockets); kDeadlineExceeded when `deadline` passes
/// first, which leaves the stream unusable; kInternal for other errors.
/// The deadline is only enforced on O_NONBLOCK descriptors (a blocking write
/// waits in the kernel). Not thread-safe per fd: one writer at a time.
Status WriteRawFrame(int fd, std::string_view body, std::size_t max_bytes = kMaxFrameBytes,
                     Clock::time_point deadline = kNoDeadline);

/// Reads one length-prefixed body. kUnavailable ("end of stream") when the
/// stream ends cleanly before the first byte of a frame (or the peer reset
/// the connection); kInternal ("truncated frame") when it ends inside a
/// frame; kResourceExhausted when the announced length exceeds `max_bytes`
/// (the body is not read, so the stream is out of step: close it);
/// kDeadlineExceeded as for WriteRawFrame (O_NONBLOCK descriptors only).
/// Never crashes on any input. Not thread-safe per fd.
StatusOr<std::string> ReadRawFrame(int fd, std::size_t max_bytes = kMaxFrameBytes,
                                   Clock::time_point deadline = kNoDeadline);

/// EncodeFrame + WriteRawFrame with kMaxFrameBytes; same failures.
Status WriteFrame(int fd, const Frame& frame, Clock::time_point deadline = kNoDeadline);

/// ReadRawFrame + DecodeFrame with kMaxFrameBytes; same failures.
StatusOr<Frame> ReadFrame(int fd, Clock::time_point deadline = kNoDeadline);

}  // namespace drc::pool
