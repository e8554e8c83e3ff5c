#pragma once

// The on-disk form of a vector of doubles in the store: a BLOB of 8 bytes
// per value, each the IEEE-754 binary64 bit pattern in little-endian byte
// order, values in vector order, no header (the count is the BLOB length
// divided by 8). It is written with explicit shifts, so the file means the
// same on any IEEE-754 host; on this x86-64 machine it equals the in-memory
// bytes. Bit patterns round-trip exactly (signed zeros, subnormals); the
// store rejects NaN and infinities before encoding, so none are ever stored.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"

namespace drc::store {

/// Bytes per stored double.
inline constexpr std::size_t kBytesPerDouble = 8;

/// Encodes `values` as described above. Throws only std::bad_alloc.
std::vector<unsigned char> EncodeDoubles(std::span<const double> values);

/// Decodes a BLOB written by EncodeDoubles. Fails with kInternal naming
/// `what` (e.g. "nominal of controller 3fa0...") when the length is not a
/// multiple of 8, or differs from `expected_count` values when one is given:
/// either means the file was damaged or written by something else.
/// Throws only std::bad_alloc.
StatusOr<std::vector<double>> DecodeDoubles(std::span<const unsigned char> bytes, const std::string& what,
                                            std::optional<std::size_t> expected_count = std::nullopt);

/// The first non-finite entry of `values` as an invalid-argument Status at
/// `field`/index (a JSON pointer), or ok when all are finite.
Status CheckFinite(std::span<const double> values, const std::string& field);

}  // namespace drc::store
