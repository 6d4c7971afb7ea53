#pragma once
// The PRO4 protocol of the VideoRay Pro 4 (docs/protocols/videoray.md, "Pro 4"): addressed CSR
// register packets with two XOR checksums.
//
//   SYNC1 SYNC2 NETWORK_ID FLAGS CSR_ADDR LENGTH HDR_XSUM [u16 LEN, XOR] PAYLOAD TOTAL_XSUM
//
// Safety: the only request this header can build is a contiguous CSR *read* of one node
// (csr_read: LENGTH 0, FLAGS 0x80 | n). A request's payload is written into the ROV's register
// map before the reply is built, and the registers include the thrusters, lights, camera and
// the reboot register, so a request with a payload is not expressible here. is_csr_read()
// admits exactly the frames csr_read() builds; drivers use it as their may_send().

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/common/framer.hpp"

namespace cavemap::protocol::videoray::pro4 {

inline constexpr std::uint8_t kRequestSync1 = 0xFA;
inline constexpr std::uint8_t kRequestSync2 = 0xAF;
inline constexpr std::uint8_t kResponseSync1 = 0xFD;
inline constexpr std::uint8_t kResponseSync2 = 0xDF;
inline constexpr std::size_t kHeaderSize = 7;  // PROTOCOL_PRO4_HEADER_SIZE
// LENGTH 0xFF: a u16 LE length and an XOR byte of those two follow the header.
inline constexpr std::uint8_t kLengthExtended = 0xFF;
inline constexpr std::size_t kExtendedLengthSize = 3;
// The framer's bound on a payload. The whole register map is 256 bytes, so a read reply is at
// most 257; the extended form allows 65535, which nothing cavemap decodes needs.
inline constexpr std::size_t kMaxPayload = 1024;

// NETWORK_ID: 0x01-0x3F one node; bit 0x40 relay request; bit 0x80 multicast, 0xFF broadcast.
inline constexpr std::uint8_t kNodeRelayFlag = 0x40;
inline constexpr std::uint8_t kNodeMulticastFlag = 0x80;
inline constexpr std::uint8_t kRovNode = 0x01;  // "the ROV is node 1"

// FLAGS: 0x00 no reply, 0x01-0x7F device-specific reply, 0x80 | n (n >= 1) read n registers.
inline constexpr std::uint8_t kFlagCsrRead = 0x80;
inline constexpr std::uint8_t kMaxReadLength = 0x7F;

inline constexpr std::uint8_t kDeviceTypeRov = 0x01;  // first payload byte of every reply

// CSR registers (PRO4_CSR_memory_map.xls), little-endian int16.
namespace reg {
inline constexpr std::uint8_t kLastControl = 0x0D;         // 0x00-0x0D thrusters ... auto-heading
inline constexpr std::uint8_t kAttitudeSensorType = 0x64;  // 0 KCF node, 1 VN100
inline constexpr std::uint8_t kPressure = 0x66;            // mbar (absolute)
inline constexpr std::uint8_t kHeading = 0x68;             // degrees × 10 (firmware differs)
inline constexpr std::uint8_t kPitch = 0x6A;
inline constexpr std::uint8_t kRoll = 0x6C;
inline constexpr std::uint8_t kWaterTemp = 0x7A;      // °C × 100
inline constexpr std::uint8_t kTopOfCsr = 0xF0;       // a "dump" (FLAGS 0x80) stops below it
inline constexpr std::uint8_t kCustomCommand = 0xF0;  // any request here is a command
inline constexpr std::uint8_t kNodeId = 0xFB;
inline constexpr std::uint8_t kGroupId = 0xFC;
inline constexpr std::uint8_t kUtility = 0xFE;  // 0xFE-0xFF; 0xDEAD reboots
}  // namespace reg

// Device-specific reply types (pro4_specific_response.h).
enum class DeviceSpecific : std::uint8_t {
  ack = 1,                        // just the device type
  attitude_depth = 2,             // int16 heading, pitch, roll, depth
  attitude_depth_water_temp = 3,  // ... + int16 water temperature
  attitude_depth_health = 4,      // ... + int16 internal temperature, humidity
  full_csr = 5,
};

// The registers no request may ever name (docs/protocols/videoray.md, "Safety"): thrusters, lights,
// tilt, focus, auto-depth and auto-heading; the custom command; node and group ID; utility/reboot.
[[nodiscard]] constexpr bool is_forbidden_address(unsigned addr) {
  return addr <= reg::kLastControl || addr == reg::kCustomCommand || addr == reg::kNodeId ||
         addr == reg::kGroupId || addr >= reg::kUtility;
}

[[nodiscard]] constexpr bool is_single_node(std::uint8_t node) {
  return node != 0 && (node & (kNodeRelayFlag | kNodeMulticastFlag)) == 0;
}

[[nodiscard]] std::uint8_t xor_of(Bytes bytes);

struct Header {
  bool response = false;  // FD DF (a device's reply) or FA AF (a request)
  std::uint8_t node = 0;
  std::uint8_t flags = 0;
  std::uint8_t address = 0;
  std::size_t length = 0;  // payload bytes; a reply's count its device-type byte
};

struct Packet {
  Header header;
  Bytes payload;  // a view into the frame
};

// A whole framed packet (both checksums verified again), or what is wrong with it.
[[nodiscard]] tl::expected<Packet, DecodeError> parse_packet(Bytes frame);

// The only request cavemap can send.
class ReadRequest {
 public:
  [[nodiscard]] const ByteVector& bytes() const { return bytes_; }
  [[nodiscard]] std::uint8_t node() const { return bytes_[2]; }
  [[nodiscard]] std::uint8_t address() const { return bytes_[4]; }
  [[nodiscard]] std::uint8_t count() const {
    return static_cast<std::uint8_t>(bytes_[3] & kMaxReadLength);
  }

 private:
  friend tl::expected<ReadRequest, std::string> csr_read(std::uint8_t, std::uint8_t, std::uint8_t);
  explicit ReadRequest(ByteVector bytes) : bytes_(std::move(bytes)) {}
  ByteVector bytes_;
};

// "Reply with n registers from addr": `FA AF node 80|n addr 00 hdr_xsum 00`. Refused (with the
// reason) unless node is a single node (0x01-0x3F), 1 <= n <= 127, and every register read lies
// in 0x0E..0xEF, clear of every forbidden address and of the custom command register.
[[nodiscard]] tl::expected<ReadRequest, std::string> csr_read(std::uint8_t node, std::uint8_t addr,
                                                              std::uint8_t n);

// True exactly for the bytes of csr_read(node, addr, n) for some valid addr and n.
[[nodiscard]] bool is_csr_read(Bytes bytes, std::uint8_t node);

// Why `bytes` is not such a read, in words (for the simulator's safety report); empty if it is.
[[nodiscard]] std::string why_not_csr_read(Bytes bytes, std::uint8_t node);

// A device's reply (the simulator's side): `FD DF node flags addr len hdr device_type data xsum`,
// with the extended length form when device type + data exceed 254 bytes.
[[nodiscard]] ByteVector encode_response(std::uint8_t node, std::uint8_t flags, std::uint8_t addr,
                                         std::uint8_t device_type, Bytes data);

// Frames requests and replies with both checksums verified, the length bounded by kMaxPayload,
// and every rejected byte after the first examined again as a possible sync start.
[[nodiscard]] std::unique_ptr<Framer> make_framer();

}  // namespace cavemap::protocol::videoray::pro4
