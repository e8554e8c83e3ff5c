#include "fuzz/fuzz_bytes.h"

#include <algorithm>
#include <bit>
#include <limits>

namespace drc::fuzz {

std::uint64_t ByteReader::Integer(std::size_t bytes) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < bytes && offset_ < bytes_.size(); ++i, ++offset_) {
    value |= std::uint64_t{static_cast<unsigned char>(bytes_[offset_])} << (8 * i);
  }
  return value;
}

std::uint8_t ByteReader::U8() { return static_cast<std::uint8_t>(Integer(1)); }
std::uint16_t ByteReader::U16() { return static_cast<std::uint16_t>(Integer(2)); }
std::uint32_t ByteReader::U32() { return static_cast<std::uint32_t>(Integer(4)); }
std::uint64_t ByteReader::U64() { return Integer(8); }
double ByteReader::Double() { return std::bit_cast<double>(Integer(8)); }

std::string ByteReader::String() {
  const std::size_t announced = U16();
  const std::size_t length = std::min(announced, remaining());
  std::string text(bytes_.substr(offset_, length));
  offset_ += length;
  return text;
}

std::vector<double> ByteReader::Doubles() {
  const std::size_t announced = U16();
  const std::size_t count = std::min(announced, remaining() / sizeof(double));
  std::vector<double> values(count);
  for (double& value : values) value = Double();
  return values;
}

std::string_view ByteReader::Rest() {
  std::string_view rest = bytes_.substr(offset_);
  offset_ = bytes_.size();
  return rest;
}

void ByteWriter::Integer(std::uint64_t value, std::size_t bytes) {
  for (std::size_t i = 0; i < bytes; ++i) bytes_.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

void ByteWriter::Double(double value) { U64(std::bit_cast<std::uint64_t>(value)); }

void ByteWriter::String(std::string_view text) {
  const std::size_t length = std::min<std::size_t>(text.size(), std::numeric_limits<std::uint16_t>::max());
  U16(static_cast<std::uint16_t>(length));
  bytes_.append(text.substr(0, length));
}

void ByteWriter::Doubles(const std::vector<double>& values) {
  const std::size_t count = std::min<std::size_t>(values.size(), std::numeric_limits<std::uint16_t>::max());
  U16(static_cast<std::uint16_t>(count));
  for (std::size_t i = 0; i < count; ++i) Double(values[i]);
}

}  // namespace drc::fuzz
