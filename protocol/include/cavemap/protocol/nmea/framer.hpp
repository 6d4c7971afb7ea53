#pragma once
// NMEA 0183 framing in the spirit of gpsd's packet sniffer (docs/protocols/nmea-kcf.md, "NMEA 0183
// framing", "Receiver quirks").
//
// A sentence starts at `$` (or `!` for AIS) and ends at LF, CR LF, CR CR LF, or a bare CR
// followed by anything else. Only printable ASCII may sit in between: a non-printable byte
// drops the candidate and is then looked at afresh (gpsd's character pushback), an embedded
// `$` or `!` drops the interrupted sentence and starts the new one. A candidate is delivered
// only with a valid `*hh` checksum (either case) directly before its line ending. Sentences
// longer than the standard's 82 characters are accepted up to kMaxSentence, gpsd's NMEA_MAX.
// Everything else is skipped and counted.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "cavemap/protocol/common/framer.hpp"

namespace cavemap::protocol::nmea {

// `$` through the last checksum digit, without the line ending (gpsd, include/gpsd.h).
inline constexpr std::size_t kMaxSentence = 130;
// CR CR LF, the longest line ending accepted (the Firefly-1a).
inline constexpr std::size_t kMaxTerminator = 3;

// The 8-bit XOR of every character of `body` (the text strictly between `$` and `*`).
[[nodiscard]] std::uint8_t checksum(std::string_view body);

class NmeaFramer final : public Framer {
 public:
  void feed(Bytes chunk, RxTime time, FrameSink& sink) override;
  void finish() override;
  void reset() override;
  [[nodiscard]] const FramerStats& stats() const override { return stats_; }

  // Why the last candidate was rejected, in words ("bad checksum: got 7C, expected 7D"); empty
  // if none was. For logs, tests and the fuzzer.
  [[nodiscard]] std::string_view last_rejection() const { return last_rejection_; }

 private:
  enum class State { ground, body, after_cr };
  void step(std::uint8_t byte, RxTime time, FrameSink& sink);
  void start(std::uint8_t byte, RxTime time);
  void complete(FrameSink& sink);
  void reject(std::string why);

  State state_ = State::ground;
  std::array<std::uint8_t, kMaxSentence + kMaxTerminator> buffer_{};
  std::size_t length_ = 0;    // bytes in buffer_, terminator included
  std::size_t body_end_ = 0;  // end of `$...*hh` within buffer_
  RxTime start_time_;
  FramerStats stats_;
  std::string last_rejection_;
};

[[nodiscard]] std::unique_ptr<Framer> make_framer();

}  // namespace cavemap::protocol::nmea
