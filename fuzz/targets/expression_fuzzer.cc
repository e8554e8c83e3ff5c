// libFuzzer target: fuzz/expression_contract.h's contract on every input.
#include <cstddef>
#include <cstdint>

#include "fuzz/expression_contract.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  drc::fuzz::AbortIfBroken(drc::fuzz::CheckExpressionContract({reinterpret_cast<const char*>(data), size}));
  return 0;
}
