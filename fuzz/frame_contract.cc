#include "fuzz/frame_contract.h"

#include <fcntl.h>
#include <unistd.h>

#include <string>

#include "server/pool/frame.h"

namespace drc::fuzz {
namespace {

using pool::Frame;

// What a pipe holds without blocking the writer; longer inputs are cut.
constexpr std::size_t kMaxStreamBytes = 60000;

bool SameFrame(const Frame& a, const Frame& b) {
  return a.kind == b.kind && a.job_id == b.job_id && a.deadline_ns == b.deadline_ns &&
         a.status.code() == b.status.code() && a.status.message() == b.status.message() &&
         a.status.field() == b.status.field() && a.payload == b.payload;
}

std::uint32_t LittleEndian32(std::string_view bytes) {
  std::uint32_t value = 0;
  for (int i = 0; i < 4; ++i) value |= std::uint32_t{static_cast<unsigned char>(bytes[i])} << (8 * i);
  return value;
}

Status CheckBody(std::string_view body) {
  const StatusOr<Frame> frame = pool::DecodeFrame(body);
  if (!frame.ok()) {
    if (frame.status().code() != StatusCode::kInternal || frame.status().message().rfind("malformed frame: ", 0) != 0) {
      return ContractBroken("DecodeFrame failed with " + frame.status().ToString() +
                            ", not internal \"malformed frame: ...\"");
    }
    return Status();
  }
  const std::size_t status_bytes =
      frame->status.ok() ? 0 : frame->status.message().size() + frame->status.field().size();
  if (frame->status.ok() != (body[4] == 0 && body[5] == 0 && body[6] == 0 && body[7] == 0)) {
    return ContractBroken("DecodeFrame's status does not follow the status code field");
  }
  const std::size_t announced = LittleEndian32(body.substr(24)) + std::size_t{LittleEndian32(body.substr(28))};
  if (frame->payload.size() != body.size() - pool::kFrameHeaderBytes - announced ||
      (!frame->status.ok() && status_bytes != announced)) {
    return ContractBroken("DecodeFrame's status text and payload do not fill the body");
  }
  const std::string encoded = pool::EncodeFrame(*frame);
  const StatusOr<Frame> again = pool::DecodeFrame(encoded);
  if (!again.ok()) return ContractBroken("DecodeFrame refuses what EncodeFrame wrote: " + again.status().ToString());
  if (!SameFrame(*again, *frame)) return ContractBroken("DecodeFrame(EncodeFrame(frame)) is another frame");
  return Status();
}

// Reads `stream` through a pipe with ReadRawFrame and compares every
// outcome with the one the length prefixes predict.
Status CheckStream(std::string_view stream) {
  stream = stream.substr(0, kMaxStreamBytes);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return Status();  // out of descriptors: nothing to learn
  fcntl(fds[1], F_SETPIPE_SZ, static_cast<int>(kMaxStreamBytes));
  std::size_t written = 0;
  while (written < stream.size()) {
    const ssize_t count = ::write(fds[1], stream.data() + written, stream.size() - written);
    if (count <= 0) break;
    written += static_cast<std::size_t>(count);
  }
  ::close(fds[1]);
  stream = stream.substr(0, written);

  Status result;
  std::size_t offset = 0;
  while (result.ok()) {
    const StatusOr<std::string> body = pool::ReadRawFrame(fds[0], kFuzzFrameLimitBytes);
    const std::size_t left = stream.size() - offset;
    if (left == 0) {
      if (body.ok() || body.status().code() != StatusCode::kUnavailable) {
        result = ContractBroken("ReadRawFrame at the end of the stream did not say \"end of stream\"");
      }
      break;
    }
    if (left < 4) {
      if (body.ok() || body.status().code() != StatusCode::kInternal) {
        result = ContractBroken("ReadRawFrame inside a length prefix did not say \"truncated frame\"");
      }
      break;
    }
    const std::size_t length = LittleEndian32(stream.substr(offset));
    if (length > kFuzzFrameLimitBytes) {
      if (body.ok() || body.status().code() != StatusCode::kResourceExhausted) {
        result = ContractBroken("ReadRawFrame took a frame of " + std::to_string(length) + " bytes over the limit");
      }
      break;
    }
    if (left - 4 < length) {
      if (body.ok() || body.status().code() != StatusCode::kInternal) {
        result = ContractBroken("ReadRawFrame inside a frame's body did not say \"truncated frame\"");
      }
      break;
    }
    if (!body.ok()) {
      result = ContractBroken("ReadRawFrame refused a complete frame: " + body.status().ToString());
    } else if (*body != stream.substr(offset + 4, length)) {
      result = ContractBroken("ReadRawFrame returned other bytes than the frame's");
    } else {
      result = CheckBody(*body);
    }
    offset += 4 + length;
  }
  ::close(fds[0]);
  return result;
}

}  // namespace

Status CheckFrameContract(std::string_view input) {
  DRC_RETURN_IF_ERROR(CheckBody(input));
  return CheckStream(input);
}

}  // namespace drc::fuzz
