#pragma once

// The byte formats of the binary fuzz inputs (IDL samples, worker frames):
// a reader that turns any byte string into values, never failing (a short
// input reads as zeros and empty strings), and the writer that produces
// exactly what the reader reads back, for seeds built from examples/.
//
// Encoding: integers little-endian; a double is its 8 IEEE bytes (so NaN,
// infinities and subnormals are all reachable); a string or a sequence is a
// u16 count followed by its bytes or items.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace drc::fuzz {

/// Reads values off the front of a byte string. Past the end every read
/// yields 0 / empty, so any input is a valid (if short) value sequence.
class ByteReader {
 public:
  /// `bytes` must outlive the reader.
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}

  /// One byte.
  std::uint8_t U8();
  /// Two bytes.
  std::uint16_t U16();
  /// Four bytes.
  std::uint32_t U32();
  /// Eight bytes.
  std::uint64_t U64();
  /// Eight bytes as an IEEE double (any bit pattern).
  double Double();
  /// A u16 length, then that many bytes (fewer when the input ends).
  std::string String();
  /// A u16 count, then that many doubles (fewer when the input ends).
  std::vector<double> Doubles();
  /// Everything not yet read.
  std::string_view Rest();
  /// Bytes not yet read.
  std::size_t remaining() const { return bytes_.size() - offset_; }

 private:
  std::uint64_t Integer(std::size_t bytes);

  std::string_view bytes_;
  std::size_t offset_ = 0;
};

/// Appends values in ByteReader's encoding.
class ByteWriter {
 public:
  /// One byte.
  void U8(std::uint8_t value) { Integer(value, 1); }
  /// Two bytes.
  void U16(std::uint16_t value) { Integer(value, 2); }
  /// Four bytes.
  void U32(std::uint32_t value) { Integer(value, 4); }
  /// Eight bytes.
  void U64(std::uint64_t value) { Integer(value, 8); }
  /// The 8 IEEE bytes of `value`.
  void Double(double value);
  /// Length and bytes; at most 65535 bytes are kept (the reader's limit).
  void String(std::string_view text);
  /// Count and items; at most 65535 items are kept.
  void Doubles(const std::vector<double>& values);
  /// Raw bytes, no length.
  void Raw(std::string_view bytes) { bytes_.append(bytes); }
  /// What was written.
  const std::string& bytes() const { return bytes_; }

 private:
  void Integer(std::uint64_t value, std::size_t bytes);

  std::string bytes_;
};

}  // namespace drc::fuzz
