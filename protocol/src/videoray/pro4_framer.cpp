// PRO4 framing (docs/protocols/videoray.md, "Pro 4", "Parser notes"). Unlike VideoRay's reference
// parser, which drops back to UNSYNC without looking at the byte that broke the sync, every
// rejection here drops only the first byte, so the next one is tried as a sync start; both
// checksums are verified (RobustFieldAutonomyLab's Packetizer stores them but never compares); the
// length is bounded and nothing is allocated per packet.

#include "cavemap/protocol/videoray/pro4.hpp"
#include "scanning_framer.hpp"

namespace cavemap::protocol::videoray::pro4 {
namespace {

class Pro4Framer final : public ScanningFramer {
 protected:
  [[nodiscard]] Verdict classify(Bytes c) const override {
    std::uint8_t second = 0;
    if (c[0] == kRequestSync1) {
      second = kRequestSync2;
    } else if (c[0] == kResponseSync1) {
      second = kResponseSync2;
    } else {
      return Verdict::not_start();
    }
    if (c.size() < 2) return Verdict::need_more();
    if (c[1] != second) return Verdict::not_start();
    if (c.size() < kHeaderSize) return Verdict::need_more();
    if (xor_of(c.first(kHeaderSize - 1)) != c[kHeaderSize - 1]) return Verdict::bad();

    std::size_t payload_start = kHeaderSize;
    std::size_t length = c[5];
    if (c[5] == kLengthExtended) {
      payload_start += kExtendedLengthSize;
      if (c.size() < payload_start) return Verdict::need_more();
      if ((c[7] ^ c[8]) != c[9]) return Verdict::bad();
      length = read_u16le(c, 7);
    }
    if (length > kMaxPayload) return Verdict::overrun();
    const std::size_t size = payload_start + length + 1;
    if (c.size() < size) return Verdict::need_more();
    // TOTAL_XSUM covers every byte from SYNC1 to the last payload byte.
    if (xor_of(c.first(size - 1)) != c[size - 1]) return Verdict::bad();
    return Verdict::frame(size);
  }
};

}  // namespace

std::unique_ptr<Framer> make_framer() {
  return std::make_unique<Pro4Framer>();
}

}  // namespace cavemap::protocol::videoray::pro4
