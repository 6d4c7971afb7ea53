#pragma once
// Head -> host encoders: what a SeaNet head sends (docs/protocols/seanet.md §2, §5). The simulated
// head emits only what these produce, and every decoder test round-trips through them.

#include <cstdint>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::protocol::seanet {

// Header bytes every head reply carries: Tx = the head's node, Rx = the host, node = the head.
struct ReplyNodes {
  std::uint8_t head = kSonarNode;
  std::uint8_t host = kHostNode;
};

[[nodiscard]] ByteVector encode_alive(const SonarAlive& alive, ReplyNodes nodes = {});
[[nodiscard]] ByteVector encode_version(const SonarVersion& version, ReplyNodes nodes = {});
// `payload` is packet bytes 13 .. end-2 (so packet byte 19, the DST marker, is payload[6]).
[[nodiscard]] ByteVector encode_bbuser(Bytes payload, ReplyNodes nodes = {});
[[nodiscard]] ByteVector encode_aux(Bytes data, ReplyNodes nodes = {});
// Any other reply (FPGA version/calibration data): the payload carried as it is.
[[nodiscard]] ByteVector encode_other(std::uint8_t type, Bytes payload, ReplyNodes nodes = {});

// mtHeadData from a ping: every header field from `ping`, Dbytes from its intensities. 8-bit when
// ping.adc8, else 4-bit: each 0..255 intensity rounded to the nearest 1/17 step and packed two per
// byte in `order` (an odd count gets a zero pad bin). `appended` bytes go between the bins and the
// LF (head status bit 7 is set when there are any). The count byte is 0, as on real heads (§1).
[[nodiscard]] ByteVector encode_head_data(const SonarPing& ping,
                                          NibbleOrder order = NibbleOrder::high_first,
                                          Bytes appended = {}, ReplyNodes nodes = {});

// Layout of a BBUser payload the simulated head sends, with the two documented facts set
// (DST marker at packet byte 19, duplex at byte 146) and zeros elsewhere; `long_form` gives the
// 264-byte packet (250-byte payload), otherwise 175 bytes.
[[nodiscard]] ByteVector make_bbuser_payload(bool dst, bool full_duplex, bool long_form = true);

}  // namespace cavemap::protocol::seanet
