#pragma once

// The worker message codec's contract (operations/worker_message.h) on any
// payload bytes, as drcd's workers and job runner decode them:
//   - DecodeWorkerMessage fails only with internal "malformed worker
//     message: ..." or yields a message that EncodeWorkerMessage writes as a
//     payload decoding to the same message (the same JSON, the same numbers
//     bit for bit);
//   - ReadNumbers on the body and on each of its members (and their
//     members) fails only with internal "malformed worker message: ..."
//     naming what it read, or returns exactly the `count` numbers from
//     `offset` on, all finite.
// Fuzz input: the payload itself.

#include <string_view>

#include "fuzz/contract_status.h"

namespace drc::fuzz {

/// Runs both checks on `payload`.
Status CheckWorkerMessageContract(std::string_view payload);

}  // namespace drc::fuzz
