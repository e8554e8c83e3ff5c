#pragma once

// The payload of a frame between drcd and a solver worker (a job or a
// reply), and how long numeric arrays travel in it.
//
//   JSON text [ NUL  binary numbers ]
//
// The JSON text is the message's structure; when `numbers` is not empty it
// is followed by one NUL byte and the numbers, 8 bytes each, IEEE-754
// binary64 in the host's byte order (both ends are the same binary on the
// same host). A JSON serializer never writes a raw NUL (it escapes one in a
// string as \u0000), so the first NUL ends the text.
//
// Why: a controller's plan, nominal state and error scenarios are thousands
// of doubles; as JSON text each is printed with 17 digits and parsed back
// on every step, which cost more than a P-box solve. In `numbers` they are
// copied, bit for bit (signed zeros and all). The JSON holds a reference
// {"offset": o, "count": c} (entries o .. o + c - 1 of `numbers`) where the
// array would be.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/json_parse.h"
#include "common/status.h"

namespace drc::operations {

/// One job or reply payload. Plain value type.
struct WorkerMessage {
  nlohmann::json body;          ///< the structure, with references into `numbers`
  std::vector<double> numbers;  ///< the long arrays, back to back
};

/// The payload bytes of `message` (see the file comment). Throws only
/// std::bad_alloc.
std::string EncodeWorkerMessage(const WorkerMessage& message);

/// The limits a payload of drcd's or its worker's own is decoded with: its
/// whole text (the arrays, stored scenarios among them, may be longer than
/// any request's) and one level deeper than a request, which a job wraps.
JsonLimits WorkerMessageLimits(std::string_view payload);

/// Inverse of EncodeWorkerMessage, bit-exact. The text is parsed strictly
/// within `limits`; the binary part must be a whole number of doubles.
/// Failures are kInternal ("malformed worker message: ..."): a payload is
/// always drcd's or its worker's own, so a bad one is a bug, not a user's
/// error.
StatusOr<WorkerMessage> DecodeWorkerMessage(std::string_view payload, const JsonLimits& limits);

/// Appends `values` to `numbers` and returns the reference to put in the
/// JSON where the array would be. Throws only std::bad_alloc.
nlohmann::json AppendNumbers(std::span<const double> values, std::vector<double>* numbers);

/// The array `reference` points to in `numbers`. Fails with kInternal
/// naming `what` when the reference is not {"offset", "count"} with
/// non-negative integers inside `numbers`, or when an entry is not finite
/// (only finite numbers are ever sent).
StatusOr<std::vector<double>> ReadNumbers(const nlohmann::json& reference, const std::vector<double>& numbers,
                                          const std::string& what);

}  // namespace drc::operations
