#pragma once

// The hand-written part of the hostile table: every limit at and past its
// bound (body size, nesting, scenario counts, horizon, dimensions, runs) and
// the extreme values that once got a 5xx, a hang or a crash from drcd.

#include <vector>

#include "tests/hostile/hostile_cases.h"

namespace drc::hostile {

/// Appends the limit cases; `examples` is LoadExampleRequests's answer.
void AddLimitCases(const CaseContext& context, const std::vector<ExampleRequest>& examples,
                   std::vector<HostileCase>* cases);

}  // namespace drc::hostile
