#pragma once

// The one place where the solvers' names for their arguments meet the
// request's fields. The MPC solvers (TubeController, ErrorScenarios) name a
// bad argument by its path in their own terms (solvers/mpc/argument_path.h:
// "input_upper[1]", "constraints[0].method.epsilon"); a controller or
// experiment request spells some of them differently, and its clients get
// the request's JSON pointer ("/input_bounds/upper/1").

#include "common/status.h"

namespace drc::operations {

/// `status` with its field turned from a solver's argument path into the
/// controller or experiment request's JSON pointer: the path's leading
/// members are renamed by the table in request_fields.cc (the longest
/// matching entry), then spelled as a pointer. A field that already is a
/// pointer (a layer that reports request fields itself) or empty is kept.
Status InRequestTerms(const Status& status);

}  // namespace drc::operations
