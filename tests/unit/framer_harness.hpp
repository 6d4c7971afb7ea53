#pragma once
// Runs a framer over byte strings for tests: collects the frames (bytes and time) and can feed
// the same input split at every byte boundary, so a test can prove framing does not depend on
// how reads happen to chunk the stream.

#include <functional>
#include <initializer_list>
#include <memory>
#include <vector>

#include "cavemap/protocol/common/framer.hpp"

namespace cavemap::test {

// The byte strings one after the other.
inline protocol::ByteVector concat(std::initializer_list<protocol::ByteVector> parts) {
  protocol::ByteVector out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

struct CollectedFrame {
  protocol::ByteVector bytes;
  protocol::RxTime time;
  friend bool operator==(const CollectedFrame&, const CollectedFrame&) = default;
};

class FrameCollector final : public protocol::FrameSink {
 public:
  void on_frame(const protocol::Frame& f) override {
    frames.push_back({protocol::ByteVector(f.bytes.begin(), f.bytes.end()), f.time});
  }
  std::vector<CollectedFrame> frames;
};

struct FramingResult {
  std::vector<protocol::ByteVector> frames;
  protocol::FramerStats stats;
};

// The whole input in one chunk, then finish().
inline FramingResult frame_all(protocol::Framer& framer, protocol::Bytes input) {
  FrameCollector c;
  framer.feed(input, {}, c);
  framer.finish();
  FramingResult r;
  for (auto& f : c.frames) r.frames.push_back(f.bytes);
  r.stats = framer.stats();
  return r;
}

// The input in chunks of at most `piece` bytes, then finish().
inline FramingResult frame_in_pieces(protocol::Framer& framer, protocol::Bytes input,
                                     std::size_t piece) {
  FrameCollector c;
  for (std::size_t i = 0; i < input.size(); i += piece) {
    framer.feed(input.subspan(i, std::min(piece, input.size() - i)), {}, c);
  }
  framer.finish();
  FramingResult r;
  for (auto& f : c.frames) r.frames.push_back(f.bytes);
  r.stats = framer.stats();
  return r;
}

// For every split point k, feeds input[0, k) then input[k, n) and calls check(result).
inline void for_every_split(const std::function<std::unique_ptr<protocol::Framer>()>& make,
                            protocol::Bytes input,
                            const std::function<void(const FramingResult&, std::size_t)>& check) {
  for (std::size_t k = 0; k <= input.size(); ++k) {
    auto framer = make();
    FrameCollector c;
    framer->feed(input.first(k), {}, c);
    framer->feed(input.subspan(k), {}, c);
    framer->finish();
    FramingResult r;
    for (auto& f : c.frames) r.frames.push_back(f.bytes);
    r.stats = framer->stats();
    check(r, k);
  }
}

inline bool same_stats(const protocol::FramerStats& a, const protocol::FramerStats& b) {
  return a.frames == b.frames && a.bad_frames == b.bad_frames &&
         a.skipped_bytes == b.skipped_bytes && a.overruns == b.overruns;
}

}  // namespace cavemap::test
