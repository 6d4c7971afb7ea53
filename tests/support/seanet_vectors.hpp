#pragma once
// The byte strings of docs/protocols/seanet.md, verbatim, and the packets built from them, shared
// by the SeaNet unit tests, the golden-data generator and the fuzz seeds.

#include <cstdint>
#include <string_view>

#include "cavemap/protocol/common/bytes.hpp"

namespace cavemap::test::seanet_vectors {

// §1 canned host packets.
inline constexpr std::string_view kReboot = "40 30 30 30 38 08 00 FF 02 03 10 80 02 0A";
inline constexpr std::string_view kSendVersion = "40 30 30 30 38 08 00 FF 02 03 17 80 02 0A";
inline constexpr std::string_view kSendBBUser = "40 30 30 30 38 08 00 FF 02 03 18 80 02 0A";
inline constexpr std::string_view kStopAlives = "40 30 30 30 38 08 00 FF 02 03 42 80 02 0A";
inline constexpr std::string_view kSendDataZero =
    "40 30 30 30 43 0C 00 FF 02 07 19 80 02 00 00 00 00 0A";
inline constexpr std::string_view kSendDataDatasheet =  // "CA 64 B0 03" recurs in drivers
    "40 30 30 30 43 0C 00 FF 02 07 19 80 02 CA 64 B0 03 0A";

// §2 mtAlive test vector: head time 4266 ms, position 3200, HeadInf 0x5D.
inline constexpr std::string_view kAlive =
    "40 30 30 31 30 10 00 02 FF 0B 04 80 02 80 AA 10 00 00 80 0C 5D 0A";
// §2 mtVersionData from the test program.
inline constexpr std::string_view kVersion =
    "40 30 30 31 33 13 00 02 FF 0E 01 80 02 31 11 0D 8C 83 A8 00 00 3C 88 02 0A";
// §2 bytes 13-23 of the 2005 SeaNet Pro log's mtVersionData.
inline constexpr std::string_view kVersion2005Payload = "31 11 00 00 12 B0 00 00 EB 2A 02";

// §4 full 82-byte templates.
inline constexpr std::string_view kHeadCommandMicronDriverRos =
    "40 30 30 34 43 4C 00 FF 02 47 13 80 02 1D 01 23 02 99 99 99 02 66 66 66 05 A3 70 3D 06 "
    "70 3D 0A 09 28 00 3C 00 01 00 FF 18 51 08 54 54 5A 00 7D 00 19 10 8D 00 5A 00 E8 03 97 "
    "03 40 06 01 00 00 00 50 51 09 08 54 54 00 00 5A 00 7D 00 00 00 00 00 0A";
inline constexpr std::string_view kHeadCommandSonia =
    "40 30 30 34 43 4C 00 FF 02 47 13 80 02 1D 0D 23 11 99 99 99 05 E1 7A 14 00 99 99 99 05 "
    "EB 51 B8 03 32 00 64 00 60 09 A0 0F 59 3F 69 64 64 00 00 00 19 10 1A 00 2F 03 E8 03 F4 "
    "01 40 06 01 00 00 00 59 32 3F 00 69 64 00 00 64 00 00 00 00 00 00 00 0A";
// §4 reduced forms.
inline constexpr std::string_view kGainOnlySonia =
    "40 30 30 31 39 19 00 FF 02 14 13 80 02 1E 5C 32 40 00 69 64 00 00 64 00 00 00 00 00 00 00 "
    "0A";
inline constexpr std::string_view kScanReverse = "40 30 30 30 39 09 00 FF 02 04 13 80 02 0F 0A";
// §4: the 66-byte form starts so.
inline constexpr std::string_view kHeadCommand66Prefix =
    "40 30 30 33 43 3C 00 FF 02 37 13 80 02 01";

// §5 real headers. The 2017 Micron DST packet (839 bytes) up to and including its first eight
// data bytes; the rest of its 794 bins are not in docs/protocols/seanet.md.
inline constexpr std::string_view kHeadDataDst2017Start =
    "40 30 33 34 31 41 03 02 FF 00 02 80 02 39 03 11 10 00 8D 23 F4 01 33 33 33 05 3A 73 00 "
    "87 22 00 00 85 00 F2 06 0E 12 20 2E 0C 1A 03 11 00 1B 39 3C 49 1F 2C";
// The 2005 SeaKing-type V4LOG record from packet byte 7 (Tx node) on: Tx, Rx, type, sequence,
// node, then the payload's first 31 bytes (its 642 bins are not in the page).
inline constexpr std::string_view kRecord2005Start =
    "02 FF 02 80 02 A1 02 02 10 00 0D 23 64 00 99 99 99 02 58 5A 00 95 0E 00 00 21 00 60 09 "
    "A0 0F 40 00 0D 82 02";

[[nodiscard]] inline protocol::ByteVector bytes(std::string_view hex) {
  return protocol::parse_hex(hex);
}

// The 2017 DST packet completed: the page's first bytes, then deterministic bins (values
// 0..159 as on that head, §8) up to Dbytes 794, then LF. 839 bytes.
[[nodiscard]] inline protocol::ByteVector head_data_dst_2017() {
  protocol::ByteVector p = bytes(kHeadDataDst2017Start);
  std::uint32_t x = 2017;
  while (p.size() < 44 + 794) {
    x = x * 1103515245u + 12345u;
    p.push_back(static_cast<std::uint8_t>((x >> 16) % 160));
  }
  p.push_back(0x0A);
  return p;
}

// The 2005 record's packet completed the same way (§13 rebuild: count byte 0): 687 bytes.
[[nodiscard]] inline protocol::ByteVector head_data_2005() {
  const protocol::ByteVector rec = bytes(kRecord2005Start);
  protocol::ByteVector p = bytes("40 30 32 41 39 A9 02");  // binLen 681 = 687 - 6
  p.insert(p.end(), {rec[0], rec[1], 0x00, rec[2], rec[3], rec[4]});
  p.insert(p.end(), rec.begin() + 5, rec.end());
  std::uint32_t x = 2005;
  while (p.size() < 44 + 642) {
    x = x * 1103515245u + 12345u;
    p.push_back(static_cast<std::uint8_t>((x >> 16) % 192));  // max 191 on that head (§8)
  }
  p.push_back(0x0A);
  return p;
}

// The 2005 log's whole mtVersionData packet: the test program's header, the 2005 payload.
[[nodiscard]] inline protocol::ByteVector version_2005() {
  protocol::ByteVector p = bytes("40 30 30 31 33 13 00 02 FF 0E 01 80 02");
  const protocol::ByteVector payload = bytes(kVersion2005Payload);
  p.insert(p.end(), payload.begin(), payload.end());
  p.push_back(0x0A);
  return p;
}

}  // namespace cavemap::test::seanet_vectors
