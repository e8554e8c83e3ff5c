#include "server/store/double_blob.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace drc::store {

static_assert(std::numeric_limits<double>::is_iec559, "the store's BLOB layout assumes IEEE-754 doubles");
static_assert(sizeof(double) == kBytesPerDouble);

std::vector<unsigned char> EncodeDoubles(std::span<const double> values) {
  std::vector<unsigned char> bytes(values.size() * kBytesPerDouble);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto bits = std::bit_cast<std::uint64_t>(values[i]);
    for (std::size_t b = 0; b < kBytesPerDouble; ++b) {
      bytes[i * kBytesPerDouble + b] = static_cast<unsigned char>(bits >> (8 * b));
    }
  }
  return bytes;
}

StatusOr<std::vector<double>> DecodeDoubles(std::span<const unsigned char> bytes, const std::string& what,
                                            std::optional<std::size_t> expected_count) {
  if (bytes.size() % kBytesPerDouble != 0) {
    return Status(StatusCode::kInternal, "corrupt store: " + what + " has " + std::to_string(bytes.size()) +
                                             " bytes, not a multiple of 8");
  }
  const std::size_t count = bytes.size() / kBytesPerDouble;
  if (expected_count.has_value() && count != *expected_count) {
    return Status(StatusCode::kInternal, "corrupt store: " + what + " has " + std::to_string(count) +
                                             " values, expected " + std::to_string(*expected_count));
  }
  std::vector<double> values(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint64_t bits = 0;
    for (std::size_t b = 0; b < kBytesPerDouble; ++b) {
      bits |= static_cast<std::uint64_t>(bytes[i * kBytesPerDouble + b]) << (8 * b);
    }
    values[i] = std::bit_cast<double>(bits);
  }
  return values;
}

Status CheckFinite(std::span<const double> values, const std::string& field) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return Status::Invalid(field + "/" + std::to_string(i), "must be a finite number (NaN and Inf are not stored)");
    }
  }
  return Status();
}

}  // namespace drc::store
