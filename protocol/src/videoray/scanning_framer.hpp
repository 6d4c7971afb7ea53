#pragma once
// The framing loop both VideoRay framers share: look at the buffered bytes from the oldest,
// ask the format what they are, deliver or drop one byte and look again.
//
// Dropping exactly one byte after any rejection is what makes resynchronisation robust: the
// byte after a false sync start, a failed checksum or a length beyond the bound is examined
// again as a possible frame start (gpsd's character_pushback), so `FA FA AF ...` loses nothing
// and a good frame hidden behind a truncated one is still found once the bytes the truncated
// one claims have arrived and failed its checks.

#include <cstddef>
#include <deque>
#include <utility>

#include "cavemap/protocol/common/framer.hpp"

namespace cavemap::protocol::videoray {

struct Verdict {
  enum class Kind : std::uint8_t {
    need_more,  // a frame may start here; wait for more bytes
    not_start,  // this byte cannot start a frame
    bad,        // a complete candidate failed its checks (checksum, range)
    overrun,    // the candidate announces a length beyond the bound
    frame,      // `size` bytes form a frame
  };
  Kind kind = Kind::not_start;
  std::size_t size = 0;

  static Verdict need_more() { return {Kind::need_more, 0}; }
  static Verdict not_start() { return {Kind::not_start, 0}; }
  static Verdict bad() { return {Kind::bad, 0}; }
  static Verdict overrun() { return {Kind::overrun, 0}; }
  static Verdict frame(std::size_t n) { return {Kind::frame, n}; }
};

class ScanningFramer : public Framer {
 public:
  void feed(Bytes chunk, RxTime time, FrameSink& sink) final;
  void finish() final;
  void reset() final;
  [[nodiscard]] const FramerStats& stats() const final { return stats_; }

 protected:
  // What the bytes at the start of `candidate` are. `candidate` holds every buffered byte from
  // a possible frame start; the verdict must only look at what it needs.
  [[nodiscard]] virtual Verdict classify(Bytes candidate) const = 0;
  ~ScanningFramer() = default;

 private:
  void scan(FrameSink& sink);
  [[nodiscard]] RxTime time_of(std::size_t index) const;

  ByteVector buffer_;
  std::size_t start_ = 0;  // first byte of buffer_ not yet consumed
  // Receive time of each chunk, by the absolute offset of its first byte.
  std::deque<std::pair<std::uint64_t, RxTime>> chunk_times_;
  std::uint64_t buffer_offset_ = 0;  // absolute offset of buffer_[0]
  FramerStats stats_;
};

}  // namespace cavemap::protocol::videoray
