// libFuzzer target: fuzz/worker_message_contract.h's contract on every input.
#include <cstddef>
#include <cstdint>

#include "fuzz/worker_message_contract.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  drc::fuzz::AbortIfBroken(drc::fuzz::CheckWorkerMessageContract({reinterpret_cast<const char*>(data), size}));
  return 0;
}
