#pragma once
// PRO4 packets into RovTelemetry (source "pro4"), for the polling driver and for passive
// listening to Cockpit's traffic alike.
//
// - A contiguous CSR read reply (FLAGS 0x80) from the configured node, device type 0x01: every
//   register of interest that lies wholly in the reply is decoded: pressure 0x66 (mbar ->
//   depth), heading 0x68, pitch 0x6A, roll 0x6C (scaled per heading_scale), water temperature
//   0x7A (°C × 100). A reply with none of them yields no record.
// - A device-specific reply (pro4_specific_response.h): attitude + depth (type 2), + water
//   temperature in m°C (type 3), + health (type 4). The reply's FLAGS are taken as its type;
//   when they name no known type (0, or beyond 5), the type of the last device-specific request
//   seen on the stream is. An ACK (type 1) and the undocumented full-CSR type 5 carry nothing.
// - Requests (our own echo on RS-485, or Cockpit's) yield nothing; they are counted, and so
//   are writes, replies from other nodes and other device types.
//
// A value out of its physical range (a heading beyond ±360°, which is what a wrong
// heading_scale gives) is a DecodeError naming the register, and the frame yields nothing.

#include <cstdint>
#include <optional>

#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/videoray/count_hook.hpp"
#include "cavemap/protocol/videoray/options.hpp"

namespace cavemap::protocol::videoray::pro4 {

struct DecoderCounters {
  std::uint64_t replies = 0;            // decoded into telemetry
  std::uint64_t requests = 0;           // requests seen (echo, or another master)
  std::uint64_t writes_seen = 0;        // requests with a payload (another master's commands)
  std::uint64_t other_nodes = 0;        // replies from a node other than the configured one
  std::uint64_t other_devices = 0;      // replies whose device type is not a Pro 4 ROV
  std::uint64_t without_telemetry = 0;  // ACKs, reads of other registers
};

class Decoder final : public FrameDecoder {
 public:
  explicit Decoder(Pro4Options options, CountHook hook = {});
  DecodeResult decode(const Frame& frame, RecordSink& out) override;
  [[nodiscard]] const DecoderCounters& counters() const { return counters_; }

 private:
  void count(std::uint64_t& counter, std::string_view name);

  Pro4Options options_;
  CountHook hook_;
  DecoderCounters counters_;
  std::optional<std::uint8_t> last_device_specific_request_;
};

}  // namespace cavemap::protocol::videoray::pro4
