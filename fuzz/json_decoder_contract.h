#pragma once

// The JSON codec's contract on any text (api/json_codec.h,
// api/controller_codec.h), for every request type and every response type:
//   - ParseJson never crashes and fails with invalid-argument (or
//     resource-exhausted for size) at a valid JSON pointer;
//   - a decoder fails only with invalid-argument or resource-exhausted, at
//     a valid JSON pointer that names the offending value or a member
//     missing from an object that is there (its parent exists);
//   - what a decoder accepts, Encode writes as text that ParseJson and the
//     same decoder accept again and that encodes to the same text.

#include <string>
#include <string_view>
#include <vector>

#include "fuzz/contract_status.h"

namespace drc::fuzz {

/// Runs the checks on `text`. When `accepted` is given it receives the
/// names of the decoders that accepted the document ("tighten request",
/// "controller view", ...).
Status CheckJsonDecoderContract(std::string_view text, std::vector<std::string>* accepted = nullptr);

}  // namespace drc::fuzz
