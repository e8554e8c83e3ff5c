// libFuzzer target: fuzz/http_contract.h's contract on every input.
#include <cstddef>
#include <cstdint>

#include "fuzz/http_contract.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  drc::fuzz::AbortIfBroken(drc::fuzz::CheckHttpContract({reinterpret_cast<const char*>(data), size}));
  return 0;
}
