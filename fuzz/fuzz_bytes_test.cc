#include "fuzz/fuzz_bytes.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace drc::fuzz {
namespace {

TEST(FuzzBytesTest, WhatTheWriterWritesTheReaderReads) {
  ByteWriter writer;
  writer.U8(0xAB);
  writer.U16(0xBEEF);
  writer.U32(0xDEADBEEF);
  writer.U64(0x0123456789ABCDEFull);
  writer.Double(-2.5);
  writer.Double(std::numeric_limits<double>::quiet_NaN());
  writer.String(std::string("a\0b", 3));
  writer.Doubles({1.0, 5e-324});
  writer.Raw("tail");

  ByteReader reader(writer.bytes());
  EXPECT_EQ(reader.U8(), 0xAB);
  EXPECT_EQ(reader.U16(), 0xBEEF);
  EXPECT_EQ(reader.U32(), 0xDEADBEEFu);
  EXPECT_EQ(reader.U64(), 0x0123456789ABCDEFull);
  EXPECT_EQ(reader.Double(), -2.5);
  EXPECT_TRUE(std::isnan(reader.Double()));
  EXPECT_EQ(reader.String(), std::string("a\0b", 3));
  EXPECT_EQ(reader.Doubles(), (std::vector<double>{1.0, 5e-324}));
  EXPECT_EQ(reader.Rest(), "tail");
  EXPECT_EQ(reader.remaining(), 0u);
}

TEST(FuzzBytesTest, ReadsPastTheEndAsZerosAndShortValues) {
  // Little-endian 0x0102, then a string announcing 5 bytes with only 2 left.
  ByteReader reader(std::string_view("\x02\x01\x05\x00xy", 6));
  EXPECT_EQ(reader.U16(), 0x0102);
  EXPECT_EQ(reader.String(), "xy");
  EXPECT_EQ(reader.U64(), 0u);
  EXPECT_TRUE(reader.Doubles().empty());
  EXPECT_EQ(reader.Rest(), "");
}

TEST(FuzzBytesTest, ADoubleSequenceIsCutToWholeItems) {
  ByteWriter writer;
  writer.U16(3);
  writer.Double(1.5);
  writer.Raw("1234");  // half a double
  ByteReader reader(writer.bytes());
  EXPECT_EQ(reader.Doubles(), std::vector<double>{1.5});
}

}  // namespace
}  // namespace drc::fuzz
