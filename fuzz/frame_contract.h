#pragma once

// The worker frame codec's contract (server/pool/frame.h) on any bytes:
//   - DecodeFrame of any body fails only with internal "malformed frame: ..."
//     or yields a frame that EncodeFrame writes as a body decoding to the
//     same frame, and whose status text and payload fill the body exactly;
//   - ReadRawFrame on a stream of any bytes reads exactly the frames the
//     length prefixes announce, then ends as predicted: "end of stream"
//     (unavailable) at a frame boundary, "truncated frame" (internal) inside
//     a frame, resource-exhausted for a length over the limit.
// Fuzz input: the bytes themselves, used both as one body and as a stream.

#include <cstddef>
#include <string_view>

#include "fuzz/contract_status.h"

namespace drc::fuzz {

/// The frame size limit the stream check reads with, so that short inputs
/// reach it.
inline constexpr std::size_t kFuzzFrameLimitBytes = 4096;

/// Runs both checks on `input`.
Status CheckFrameContract(std::string_view input);

}  // namespace drc::fuzz
