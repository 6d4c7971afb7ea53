// Pro III framing (docs/protocols/videoray.md, "Pro III", "Framing without a checksum"):
// resynchronise on `28 31 02`, and let the range checks (heading <= 359, depth <= 1023) stand in
// for the checksum the protocol lacks. On a tap that merges both directions, the pilot's `23 31`
// control packets are framed too, so that the `28 31` a control packet may carry (thruster
// currents 40 and 49) is not taken for a reply.

#include "cavemap/protocol/videoray/pro3.hpp"
#include "scanning_framer.hpp"

namespace cavemap::protocol::videoray::pro3 {
namespace {

// The bytes a frame of one kind must start with, then its size.
struct Layout {
  std::uint8_t leader[3];
  std::size_t leader_size;
  std::size_t size;
};
constexpr Layout kReply{{kReplyLeader, kModelPro3, kReplyDataType}, 3, kReplySize};
constexpr Layout kControl{{kControlLeader, kModelPro3, 0}, 2, kControlSize};

class Pro3Framer final : public ScanningFramer {
 protected:
  [[nodiscard]] Verdict classify(Bytes c) const override {
    const Layout* layout = c[0] == kReplyLeader     ? &kReply
                           : c[0] == kControlLeader ? &kControl
                                                    : nullptr;
    if (layout == nullptr) return Verdict::not_start();
    for (std::size_t i = 1; i < layout->leader_size; ++i) {
      if (i >= c.size()) return Verdict::need_more();
      if (c[i] != layout->leader[i]) return Verdict::not_start();
    }
    if (c.size() < layout->size) return Verdict::need_more();
    // In range: a frame. Out of range: most likely a leader that happened to occur in other
    // bytes; the byte after it is examined again.
    return classify_frame(c.first(layout->size)) ? Verdict::frame(layout->size) : Verdict::bad();
  }
};

}  // namespace

std::unique_ptr<Framer> make_framer() {
  return std::make_unique<Pro3Framer>();
}

}  // namespace cavemap::protocol::videoray::pro3
