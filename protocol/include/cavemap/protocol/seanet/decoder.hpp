#pragma once
// Head -> host messages decoded into records (docs/protocols/seanet.md §2, §5, §7, §8, §11).
//
// Strict on each type's length (alive 22, version 25, head data = 45 + Dbytes = total + 14,
// aux = 16 + size): a frame that framed but does not fit its type is a decode error naming the
// mismatch, and the raw bytes stay in the log. Lenient where real heads vary: the count byte
// (0 on mtHeadData, binary length - 5 elsewhere; anything else is counted), the sequence byte
// (0x80 expected, others counted), node bytes, the head type, the BBUser length, and a surplus
// after the bins when head status bit 7 says a message is appended.

#include <cstdint>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::protocol::seanet {

struct DecoderOptions {
  NibbleOrder nibble_order = NibbleOrder::high_first;  // §8, §16
  double speed_of_sound_mps = kDefaultSpeedOfSound;    // for bin_length_m (§7)
  SonarMounting mounting;                              // stamped on every ping
};

// Oddities in fields that are not rejected (§11 "lenient" rows), for the device's counters.
struct DecoderCounters {
  std::uint64_t count_byte_unexpected = 0;  // count byte neither 0 (head data) nor binLen - 5
  std::uint64_t sequence_unexpected = 0;    // sequence byte other than 0x80
  std::uint64_t adc8_status_mismatch = 0;   // HdCtrl adc8on disagrees with head status bit 4
  std::uint64_t bbuser_unusual_length = 0;  // mtBBUserData neither 175 nor 264 bytes
  std::uint64_t host_commands = 0;          // host -> head packets in the stream (a tee)
};

// Each takes one framed packet (check_framing passed) of the matching type.
[[nodiscard]] tl::expected<SonarAlive, DecodeError> decode_alive(Bytes packet);
[[nodiscard]] tl::expected<SonarVersion, DecodeError> decode_version(Bytes packet);
[[nodiscard]] tl::expected<SonarBBUser, DecodeError> decode_bbuser(Bytes packet);
[[nodiscard]] tl::expected<SonarAux, DecodeError> decode_aux(Bytes packet);
// 8-bit bins as they are; 4-bit bins unpacked in `nibble_order` and scaled x17 to 0..255 (§8).
// HdCtrl adc8on (the echo of the command) decides the bin width.
[[nodiscard]] tl::expected<SonarPing, DecodeError> decode_head_data(Bytes packet,
                                                                    const DecoderOptions& options);

class Decoder final : public FrameDecoder {
 public:
  explicit Decoder(DecoderOptions options = {}) : options_(options) {}
  // Any framed packet: a typed record for the types above, SonarOther for the rest.
  DecodeResult decode(const Frame& frame, RecordSink& out) override;

  [[nodiscard]] const DecoderCounters& counters() const { return counters_; }
  [[nodiscard]] const DecoderOptions& options() const { return options_; }

 private:
  DecoderOptions options_;
  DecoderCounters counters_;
};

}  // namespace cavemap::protocol::seanet
