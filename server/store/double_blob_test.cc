// Tests of the BLOB layout of stored doubles (see double_blob.h).
#include "server/store/double_blob.h"

#include <cmath>
#include <numbers>
#include <limits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::Bits;

TEST(StoreDoubleBlobTest, LayoutIsLittleEndianBinary64) {
  // 1.0 is 0x3FF0000000000000; -2.0 is 0xC000000000000000.
  const std::vector<double> values = {1.0, -2.0};
  EXPECT_THAT(EncodeDoubles(values), ElementsAre(0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x3F,  //
                                                 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xC0));
}

TEST(StoreDoubleBlobTest, RoundTripsEveryFiniteBitPattern) {
  const std::vector<double> values = {0.0,
                                      -0.0,
                                      std::numeric_limits<double>::denorm_min(),
                                      -std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::min(),
                                      std::numeric_limits<double>::max(),
                                      std::numeric_limits<double>::lowest(),
                                      std::nextafter(1.0, 2.0),
                                      std::numbers::pi,
                                      -1e-300};
  const std::vector<unsigned char> bytes = EncodeDoubles(values);
  ASSERT_EQ(bytes.size(), values.size() * kBytesPerDouble);
  StatusOr<std::vector<double>> decoded = DecodeDoubles(bytes, "test values", values.size());
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(Bits(*decoded), Bits(values));
}

TEST(StoreDoubleBlobTest, EmptyRoundTrips) {
  StatusOr<std::vector<double>> decoded = DecodeDoubles({}, "nothing");
  ASSERT_TRUE(decoded.ok());
  EXPECT_TRUE(decoded->empty());
}

TEST(StoreDoubleBlobTest, RejectsLengthsThatAreNotWholeDoubles) {
  const std::vector<unsigned char> bytes(13, 0);
  StatusOr<std::vector<double>> decoded = DecodeDoubles(bytes, "plan of controller x");
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), StatusCode::kInternal);
  EXPECT_THAT(decoded.status().message(), HasSubstr("plan of controller x"));
  EXPECT_THAT(decoded.status().message(), HasSubstr("13 bytes"));
}

TEST(StoreDoubleBlobTest, RejectsAnUnexpectedCount) {
  const std::vector<unsigned char> bytes = EncodeDoubles(std::vector<double>{1, 2, 3});
  StatusOr<std::vector<double>> decoded = DecodeDoubles(bytes, "scenarios", 4);
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), StatusCode::kInternal);
  EXPECT_THAT(decoded.status().message(), HasSubstr("expected 4"));
}

TEST(StoreDoubleBlobTest, CheckFiniteNamesTheFirstBadEntry) {
  const std::vector<double> values = {1.0, std::numeric_limits<double>::infinity(), std::nan("")};
  Status status = CheckFinite(values, "/state/nominal");
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "/state/nominal/1");
  EXPECT_TRUE(CheckFinite(std::vector<double>{0.0, -1.0}, "/x").ok());
}

}  // namespace
}  // namespace drc::store
