#include "common/instruction_sets.h"

#include <gtest/gtest.h>

#include <string>

namespace drc {
namespace {

std::string Missing(unsigned compiled, unsigned supported, std::size_t size = 128) {
  std::string buffer(size, 'x');
  const int count = MissingInstructionSets(compiled, supported, buffer.data(), size);
  buffer.resize(std::string(buffer.c_str()).size());
  return std::to_string(count) + ":" + buffer;
}

TEST(InstructionSets, MissingOnesAreNamedInOrder) {
  const unsigned avx2 = 1U << 6, fma = 1U << 7, avx512f = 1U << 10, sse3 = 1U << 0;
  EXPECT_EQ(Missing(sse3 | avx2 | fma | avx512f, sse3 | fma), "2:avx2, avx512f");
  EXPECT_EQ(Missing(sse3 | avx2, sse3 | avx2 | fma), "0:");
  EXPECT_EQ(Missing(0, 0), "0:");
}

TEST(InstructionSets, AShortBufferIsTruncatedAndTerminated) {
  const unsigned avx2 = 1U << 6, avx512f = 1U << 10;
  EXPECT_EQ(Missing(avx2 | avx512f, 0, 8), "2:avx2, a");
  EXPECT_EQ(Missing(avx2 | avx512f, 0, 1), "2:");
}

TEST(InstructionSets, TheBitsAreDistinct) {
  unsigned all = 0;
  for (const InstructionSet& set : kInstructionSets) {
    EXPECT_EQ(all & set.bit, 0U) << set.name;
    all |= set.bit;
  }
}

// The build runs its tests on the processor it was configured for (DRC_CPU
// defaults to the machine's level), so nothing compiled may be missing.
TEST(InstructionSets, ThisProcessorRunsThisBuild) {
  EXPECT_EQ(Missing(CompiledInstructionSets(), SupportedInstructionSets()), "0:");
}

#if defined(__AVX2__) && defined(__FMA__)
TEST(InstructionSets, AnAvx2BuildSaysSo) {
  EXPECT_NE(CompiledInstructionSets() & (1U << 6), 0U);
  EXPECT_NE(CompiledInstructionSets() & (1U << 7), 0U);
  EXPECT_NE(SupportedInstructionSets() & (1U << 6), 0U);
}
#endif

}  // namespace
}  // namespace drc
