#pragma once

#include <cstddef>
#include <string>

#include "common/status.h"

namespace drc::store {

/// Hex digits of a generated id (128 bits).
inline constexpr std::size_t kIdHexDigits = 32;

/// A fresh id: 128 bits from the kernel's CSPRNG (getrandom(2), the source
/// behind /dev/urandom, without needing a file descriptor) as 32 lower-case
/// hex digits. Unguessable, so knowing one id tells nothing about another
/// owner's. kInternal when the kernel refuses randomness; thread-safe.
StatusOr<std::string> RandomHexId();

}  // namespace drc::store
