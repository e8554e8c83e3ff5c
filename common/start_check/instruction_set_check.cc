// Linked into drcd, drc and drc-dds (CMakeLists.txt): before main and
// before any of drc's static initializers (constructor priority 101), a
// processor that lacks an extension the build was compiled for (DRC_CPU)
// ends the program with a message naming it and the fix, rather than with
// SIGILL somewhere in a solve. Compiled for the baseline x86-64, like the
// functions it calls; it uses only the C library.

#include <unistd.h>

#include <cstdio>

#include "common/instruction_sets.h"

namespace {

__attribute__((constructor(101))) void EndOnMissingInstructionSets() {
  char missing[256];
  if (drc::MissingInstructionSets(drc::CompiledInstructionSets(), drc::SupportedInstructionSets(), missing,
                                  sizeof missing) == 0) {
    return;
  }
  std::fprintf(stderr,
               "drc: this build uses instructions this processor lacks (%s); rebuild it here in a fresh build "
               "directory (scripts/setup.sh picks this machine's level) or configure it with -DDRC_CPU=x86-64\n",
               missing);
  ::_exit(1);
}

}  // namespace
