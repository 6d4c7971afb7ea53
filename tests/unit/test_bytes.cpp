#include <gtest/gtest.h>

#include "cavemap/protocol/common/bytes.hpp"

using namespace cavemap::protocol;

TEST(Bytes, ParseHexAcceptsSpacesAndEitherCase) {
  EXPECT_EQ(parse_hex("40 30 30 38 0a"), (ByteVector{0x40, 0x30, 0x30, 0x38, 0x0A}));
  EXPECT_EQ(parse_hex("4030\n3038"), (ByteVector{0x40, 0x30, 0x30, 0x38}));
  EXPECT_EQ(parse_hex("fF"), (ByteVector{0xFF}));
}

TEST(Bytes, ParseHexRejectsBadDigitsAndOddLength) {
  EXPECT_TRUE(parse_hex("4G").empty());
  EXPECT_TRUE(parse_hex("403").empty());
  EXPECT_TRUE(parse_hex("40-30").empty());
}

TEST(Bytes, HexDumpTruncates) {
  const ByteVector b{0x01, 0xAB, 0xFF};
  EXPECT_EQ(hex_dump(b), "01 AB FF");
  EXPECT_EQ(hex_dump(b, 2), "01 AB …");
  EXPECT_EQ(hex_dump({}), "");
}

TEST(Bytes, LittleEndianFields) {
  const ByteVector b{0x34, 0x12, 0x78, 0x56, 0xFF, 0xFF};
  EXPECT_EQ(read_u16le(b, 0), 0x1234);
  EXPECT_EQ(read_u32le(b, 0), 0x56781234u);
  EXPECT_EQ(read_i16le(b, 4), -1);
  ByteVector out;
  put_u16le(out, 0xBEEF);
  put_u32le(out, 0x01020304);
  EXPECT_EQ(out, (ByteVector{0xEF, 0xBE, 0x04, 0x03, 0x02, 0x01}));
}
