#pragma once
// VideoRay Pro III telemetry (docs/protocols/videoray.md, "Pro III"): the ROV's 7-byte reply
// `28 31 02 hh hh dd dd` to each 8-byte control packet `23 31 ...` from the pilot's control box.
//
// cavemap only listens. There is no read-only request in this protocol: every PC -> ROV packet
// sets the thrusters, lights, manipulator and camera, so this header deliberately has no
// encoder for control packets. A control packet is parsed only so that a tap carrying both
// directions frames correctly (a control packet may contain `28 31`).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/common/framer.hpp"
#include "cavemap/protocol/videoray/count_hook.hpp"
#include "cavemap/protocol/videoray/options.hpp"

namespace cavemap::protocol::videoray::pro3 {

// ROV -> PC reply.
inline constexpr std::uint8_t kReplyLeader = 0x28;  // "all VideoRay models"
inline constexpr std::uint8_t kModelPro3 = 0x31;
inline constexpr std::uint8_t kReplyDataType = 0x02;  // "data type for future use"
inline constexpr std::size_t kReplySize = 7;
inline constexpr int kMaxRawHeading = 359;  // 0-359
inline constexpr int kMaxRawDepth = 1023;   // a 10-bit count

// PC -> ROV control packet (never sent by cavemap).
inline constexpr std::uint8_t kControlLeader = 0x23;
inline constexpr std::size_t kControlSize = 8;
inline constexpr int kMaxThrusterCurrent = 220;
inline constexpr int kMaxLights = 200;

struct Reply {
  std::uint16_t raw_heading = 0;  // 0-359, before the heading correction
  std::uint16_t raw_depth = 0;    // 0-1023
};

struct ControlPacket {
  std::uint8_t port = 0, starboard = 0, vertical = 0;  // thruster currents, 0-220
  std::uint8_t lights = 0;                             // 0-200
  std::uint16_t bits = 0;  // manipulator, camera, thruster directions (LE, LABUST's layout)
};

enum class FrameKind : std::uint8_t { reply, control };

// Which kind a complete, range-checked frame is; nullopt when it is neither.
[[nodiscard]] std::optional<FrameKind> classify_frame(Bytes frame);

[[nodiscard]] tl::expected<Reply, DecodeError> parse_reply(Bytes frame);
[[nodiscard]] tl::expected<ControlPacket, DecodeError> parse_control(Bytes frame);

// The ROV's side, for the simulator. Values beyond the ranges above are the caller's bug.
[[nodiscard]] ByteVector encode_reply(const Reply& reply);

// Compass heading in degrees [0, 360) from the raw value, per the options' correction.
// LABUST's: h = 360 - raw; h < 90 ? h + 270 : h - 90, which is (270 - raw) mod 360.
[[nodiscard]] double corrected_heading_deg(int raw, const Pro3Options& options);
// And back (the simulator's side): the raw value whose correction is closest to `heading_deg`.
[[nodiscard]] int raw_heading_for(double heading_deg, const Pro3Options& options);

[[nodiscard]] double depth_m_from_raw(int raw, const Pro3Options& options);
// The nearest raw count for a depth, clamped to 0-1023 (the simulator's side).
[[nodiscard]] int raw_depth_for(double depth_m, const Pro3Options& options);

// Frames replies and control packets out of a stream that may carry either or both, with
// resynchronisation on the leaders and range checks standing in for the missing checksum.
[[nodiscard]] std::unique_ptr<Framer> make_framer();

struct DecoderCounters {
  std::uint64_t replies = 0;              // decoded into telemetry
  std::uint64_t control_packets = 0;      // seen on a merged tap
  std::uint64_t unanswered_controls = 0;  // a control packet followed by another, no reply
  std::uint64_t implausible_jumps = 0;    // replies rejected by the plausibility check
  std::uint64_t reanchors = 0;            // consistent "jumps" accepted as the new truth
};

// Replies into RovTelemetry (source "pro3"); control packets into nothing (counted).
//
// Stateful: a reply that jumps further from the last accepted one than the options allow is
// rejected (a DecodeError saying why) and counted. So that one bad reply cannot lock the
// decoder out for good, kReanchorReplies consecutive rejected replies that agree with each
// other are taken as the truth.
class Decoder final : public FrameDecoder {
 public:
  static constexpr int kReanchorReplies = 3;

  explicit Decoder(Pro3Options options, CountHook hook = {});
  DecodeResult decode(const Frame& frame, RecordSink& out) override;
  [[nodiscard]] const DecoderCounters& counters() const { return counters_; }

 private:
  struct Sample {
    double depth_m = 0.0;
    double heading_deg = 0.0;
    std::int64_t steady_ns = 0;
  };
  [[nodiscard]] bool plausible(const Sample& from, const Sample& to, std::string* why) const;
  void count(std::uint64_t& counter, std::string_view name);

  Pro3Options options_;
  CountHook hook_;
  DecoderCounters counters_;
  std::optional<Sample> accepted_;
  std::optional<Sample> candidate_;  // the latest rejected reply
  int candidate_agreeing_ = 0;       // consecutive rejected replies agreeing with each other
  bool last_was_control_ = false;
};

}  // namespace cavemap::protocol::videoray::pro3
