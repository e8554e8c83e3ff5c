#pragma once

// The x86-64 instruction-set extensions beyond the baseline that a build of
// drc may use (CMake's DRC_CPU, passed to the compiler as -march), and those
// this processor has. A binary built for x86-64-v3 (AVX2 and FMA: the
// Eigen kernels of the interior-point QP's factorization run 1.3x faster)
// dies of SIGILL on a processor without them; drcd, drc and drc-dds check at
// start (common/start_check/) and name what is missing instead.

#include <cstddef>

namespace drc {

/// One extension: its name as GCC's and clang's __builtin_cpu_supports and
/// /proc/cpuinfo spell it (modulo the dots), and its bit in the masks below.
struct InstructionSet {
  const char* name;
  unsigned bit;
};

/// The extensions checked, in the order they are named (x86-64-v2, v3, v4).
inline constexpr InstructionSet kInstructionSets[] = {
    {"sse3", 1U << 0},     {"ssse3", 1U << 1},    {"sse4.1", 1U << 2},   {"sse4.2", 1U << 3},
    {"popcnt", 1U << 4},   {"avx", 1U << 5},      {"avx2", 1U << 6},     {"fma", 1U << 7},
    {"bmi", 1U << 8},      {"bmi2", 1U << 9},     {"avx512f", 1U << 10}, {"avx512vl", 1U << 11},
    {"avx512bw", 1U << 12}, {"avx512dq", 1U << 13},
};

/// How many kInstructionSets there are.
inline constexpr int kInstructionSetCount = sizeof kInstructionSets / sizeof kInstructionSets[0];

/// The extensions this build's code was compiled to use (a mask of
/// kInstructionSets' bits; 0 on a baseline x86-64 build and on other
/// architectures). Compiled with the build's -march (compiled_instruction_sets.cc),
/// it only returns a constant, so a processor without them can run it.
unsigned CompiledInstructionSets();

// The two below are compiled for the baseline x86-64 (CMakeLists.txt), as is
// the start check, and use no C++ library templates: an inline function the
// linker may take from another (-march) object must not run before the check.

/// The extensions this processor has (CPUID, through
/// __builtin_cpu_supports; 0 on other architectures).
unsigned SupportedInstructionSets();

/// Writes the names of the extensions in `compiled` and not in `supported`,
/// separated by ", ", to `buffer` (`size` bytes, always NUL-terminated,
/// truncated if short); returns how many there are (0: the processor runs
/// everything compiled).
int MissingInstructionSets(unsigned compiled, unsigned supported, char* buffer, std::size_t size);

}  // namespace drc
