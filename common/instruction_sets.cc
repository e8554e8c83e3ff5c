#include "common/instruction_sets.h"

#include <cstdio>

namespace drc {

unsigned SupportedInstructionSets() {
  unsigned supported = 0;
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  // __builtin_cpu_supports takes only string literals.
  const bool has[kInstructionSetCount] = {
      __builtin_cpu_supports("sse3") != 0,     __builtin_cpu_supports("ssse3") != 0,
      __builtin_cpu_supports("sse4.1") != 0,   __builtin_cpu_supports("sse4.2") != 0,
      __builtin_cpu_supports("popcnt") != 0,   __builtin_cpu_supports("avx") != 0,
      __builtin_cpu_supports("avx2") != 0,     __builtin_cpu_supports("fma") != 0,
      __builtin_cpu_supports("bmi") != 0,      __builtin_cpu_supports("bmi2") != 0,
      __builtin_cpu_supports("avx512f") != 0,  __builtin_cpu_supports("avx512vl") != 0,
      __builtin_cpu_supports("avx512bw") != 0, __builtin_cpu_supports("avx512dq") != 0,
  };
  for (int i = 0; i < kInstructionSetCount; ++i) {
    if (has[i]) supported |= kInstructionSets[i].bit;
  }
#endif
  return supported;
}

int MissingInstructionSets(unsigned compiled, unsigned supported, char* buffer, std::size_t size) {
  int count = 0;
  std::size_t used = 0;
  if (size > 0) buffer[0] = '\0';
  for (const InstructionSet& set : kInstructionSets) {
    if ((compiled & set.bit) == 0 || (supported & set.bit) != 0) continue;
    if (size > used) {
      const int written = std::snprintf(buffer + used, size - used, "%s%s", count > 0 ? ", " : "", set.name);
      if (written > 0) used = used + static_cast<std::size_t>(written) < size ? used + static_cast<std::size_t>(written) : size - 1;
    }
    ++count;
  }
  return count;
}

}  // namespace drc
