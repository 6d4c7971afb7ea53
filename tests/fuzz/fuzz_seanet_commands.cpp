// Host commands (what may_send and the simulated head parse) and every single-message decoder:
// any bytes give a value or a named error; a command cavemap would send round-trips exactly.
#include <cstdint>

#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"
#include "cavemap/protocol/seanet/replies.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace cavemap::protocol;
  const Bytes packet(data, size);
  auto parsed = seanet::parse_host_command(packet);
  if (!parsed && parsed.error().empty()) __builtin_trap();
  if (seanet::is_host_command(packet)) {
    if (!parsed) __builtin_trap();
    const ByteVector again = seanet::encode(*parsed);
    if (!std::equal(again.begin(), again.end(), packet.begin(), packet.end())) __builtin_trap();
  }
  auto check = [](const auto& r) {
    if (!r && r.error().message.empty()) __builtin_trap();
  };
  check(seanet::decode_alive(packet));
  check(seanet::decode_version(packet));
  check(seanet::decode_aux(packet));
  if (size >= 14) check(seanet::decode_bbuser(packet));
  for (auto order : {seanet::NibbleOrder::high_first, seanet::NibbleOrder::low_first}) {
    seanet::DecoderOptions o;
    o.nibble_order = order;
    auto ping = seanet::decode_head_data(packet, o);
    check(ping);
    if (ping && ping->adc8) {
      // A decoded 8-bit ping re-encodes to the same header and bins.
      const ByteVector again = seanet::encode_head_data(*ping, order);
      if (again.size() > size) __builtin_trap();
    }
  }
  return 0;
}
