#include "common/instruction_sets.h"

namespace drc {

unsigned CompiledInstructionSets() {
  unsigned compiled = 0;
  // The compilers' own macros for the -march in effect, in
  // kInstructionSets' order.
#if defined(__SSE3__)
  compiled |= kInstructionSets[0].bit;
#endif
#if defined(__SSSE3__)
  compiled |= kInstructionSets[1].bit;
#endif
#if defined(__SSE4_1__)
  compiled |= kInstructionSets[2].bit;
#endif
#if defined(__SSE4_2__)
  compiled |= kInstructionSets[3].bit;
#endif
#if defined(__POPCNT__)
  compiled |= kInstructionSets[4].bit;
#endif
#if defined(__AVX__)
  compiled |= kInstructionSets[5].bit;
#endif
#if defined(__AVX2__)
  compiled |= kInstructionSets[6].bit;
#endif
#if defined(__FMA__)
  compiled |= kInstructionSets[7].bit;
#endif
#if defined(__BMI__)
  compiled |= kInstructionSets[8].bit;
#endif
#if defined(__BMI2__)
  compiled |= kInstructionSets[9].bit;
#endif
#if defined(__AVX512F__)
  compiled |= kInstructionSets[10].bit;
#endif
#if defined(__AVX512VL__)
  compiled |= kInstructionSets[11].bit;
#endif
#if defined(__AVX512BW__)
  compiled |= kInstructionSets[12].bit;
#endif
#if defined(__AVX512DQ__)
  compiled |= kInstructionSets[13].bit;
#endif
  return compiled;
}

}  // namespace drc
