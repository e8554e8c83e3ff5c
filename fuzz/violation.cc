#include "fuzz/violation.h"

#include <cstdio>
#include <cstdlib>

namespace drc::fuzz {

void AbortOnViolation(const Violation& violation) {
  if (!violation) return;
  std::fprintf(stderr, "contract violated: %s\n", violation->c_str());
  std::abort();
}

}  // namespace drc::fuzz
