#pragma once

// How the MPC layer names a bad argument: by its path in the solver's own
// terms, never by a request's field. Members are joined by '.', elements
// carry their index in brackets: "horizon", "input_upper[1]",
// "constraints[2].method.epsilon". The request layer (operations/) maps a
// path to the request's own field, so that the math does not speak the wire
// schema.
//
// Some lower layers (the constraint, kernel and robust-method checks, the
// LTI system and DARE checks) still report a pointer-style field relative to
// the object they checked ("/epsilon", "/grid/margin", "/system/A");
// NestedArgument turns such a field into a path under the argument that
// held the object.

#include <cstddef>
#include <string>
#include <string_view>

#include "common/status.h"

namespace drc {

/// `path` + "." + `member`, or `member` alone when `path` is empty.
std::string ArgumentMember(std::string_view path, std::string_view member);

/// `path` + "[" + `index` + "]".
std::string ArgumentElement(std::string_view path, std::size_t index);

/// `status` with its field, a lower layer's pointer-style field ("/grid/margin",
/// "/layers/0/weights", "" for the object itself), turned into a path under
/// `path` ("constraints[0].method.grid.margin", "constraint.layers[0].weights",
/// "constraints[0].method"). An all-digit segment becomes an element index.
/// A field that is already a path (no leading '/') is put under `path` as it is.
/// An ok `status` is returned as it is.
Status NestedArgument(const Status& status, std::string_view path);

/// The pointer-style spelling of `path` ("constraints[0].method.epsilon" ->
/// "/constraints/0/method/epsilon"; "" -> ""): for the request layer, after it
/// has renamed the solver's terms into the request's, and for the layers that
/// still report pointer-style fields.
std::string ArgumentPointer(std::string_view path);

}  // namespace drc
