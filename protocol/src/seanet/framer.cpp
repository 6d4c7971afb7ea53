#include "cavemap/protocol/seanet/framer.hpp"

#include <algorithm>
#include <cstring>

#include "cavemap/protocol/seanet/packet.hpp"

namespace cavemap::protocol::seanet {
namespace {

bool is_hex_digit(std::uint8_t c) {
  return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'F') || (c >= 'a' && c <= 'f');
}

// Position of the next '@' at or after `from`, or data.size().
std::size_t find_start(Bytes data, std::size_t from) {
  if (from >= data.size()) return data.size();
  const void* at = std::memchr(data.data() + from, kStartByte, data.size() - from);
  return at == nullptr
             ? data.size()
             : static_cast<std::size_t>(static_cast<const std::uint8_t*>(at) - data.data());
}

constexpr std::size_t kLengthPrefix = kOffBinLength + 2;  // '@', 4 hex digits, u16

}  // namespace

Framer::Framer() = default;

Framer::Candidate Framer::examine(Bytes d) {
  // Reject as early as the bytes allow, so garbage never holds the buffer.
  const std::size_t digits = std::min<std::size_t>(d.size() - 1, 4);
  for (std::size_t i = 0; i < digits; ++i) {
    if (!is_hex_digit(d[1 + i])) return {Verdict::reject, 0};
  }
  if (d.size() < kLengthPrefix) return {Verdict::need_more, kLengthPrefix};
  const std::uint16_t hex = *parse_hex_length(&d[kOffHexLength]);
  const std::uint16_t binary = read_u16le(d, kOffBinLength);
  if (hex != binary || binary < kMinBinaryLength) {
    ++stats_.bad_frames;
    return {Verdict::reject, 0};
  }
  const std::size_t total = binary + kLengthOverhead;
  if (total > kMaxPacketBytes) {
    ++stats_.overruns;
    return {Verdict::reject, 0};
  }
  if (d.size() < total) return {Verdict::need_more, total};
  if (d[total - 1] != kEndByte) {
    ++stats_.bad_frames;
    return {Verdict::reject, 0};
  }
  return {Verdict::complete, total};
}

void Framer::feed(Bytes chunk, RxTime time, FrameSink& sink) {
  while (!chunk.empty()) {
    if (pending_.empty()) {
      scan_direct(chunk, time, sink);
      return;
    }
    chunk = chunk.subspan(continue_buffered(chunk, time, sink));
  }
}

void Framer::scan_direct(Bytes chunk, RxTime time, FrameSink& sink) {
  std::size_t pos = 0;
  while (pos < chunk.size()) {
    const std::size_t at = find_start(chunk, pos);
    stats_.skipped_bytes += at - pos;
    if (at == chunk.size()) return;
    const Bytes rest = chunk.subspan(at);
    const Candidate c = examine(rest);
    switch (c.verdict) {
      case Verdict::complete:
        ++stats_.frames;
        sink.on_frame(Frame{rest.first(c.length), time});
        pos = at + c.length;
        break;
      case Verdict::reject:
        ++stats_.skipped_bytes;  // the '@'; what follows is scanned again
        pos = at + 1;
        break;
      case Verdict::need_more:
        pending_.append(rest, time);
        return;
    }
  }
}

std::size_t Framer::continue_buffered(Bytes chunk, RxTime time, FrameSink& sink) {
  std::size_t used = 0;
  for (;;) {
    if (pending_.empty()) return used;
    // The buffer holds a candidate, or what is left of one: bytes that must be scanned again.
    if (pending_.live()[0] != kStartByte) {
      const std::size_t next = find_start(pending_.live(), 0);
      stats_.skipped_bytes += next;
      pending_.drop_front(next);
      continue;
    }
    const Candidate c = examine(pending_.live());
    switch (c.verdict) {
      case Verdict::need_more: {
        if (used == chunk.size()) return used;
        // Take only what this candidate still needs: the buffer stays within one packet.
        const std::size_t take = std::min(c.length - pending_.size(), chunk.size() - used);
        pending_.append(chunk.subspan(used, take), time);
        used += take;
        break;
      }
      case Verdict::complete:
        ++stats_.frames;
        sink.on_frame(Frame{pending_.live().first(c.length), pending_.first_time()});
        // Bytes after it were taken for a longer candidate that failed: scan them too.
        pending_.drop_front(c.length);
        break;
      case Verdict::reject:
        ++stats_.skipped_bytes;  // the '@'; the rest is scanned again
        pending_.drop_front(1);
        break;
    }
  }
}

void Framer::finish() {
  stats_.skipped_bytes += pending_.size();
  pending_.clear();
}

void Framer::reset() {
  finish();
}

// Pending -------------------------------------------------------------------------------------

void Framer::Pending::append(Bytes b, RxTime time) {
  if (b.empty()) return;
  if (empty()) {
    clear();
    first_time_ = time;
  } else {
    if (head_ > 0 && head_ >= size()) {  // compact: amortised O(1) per byte
      bytes_.erase(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(head_));
      marks_.erase(marks_.begin(), marks_.begin() + static_cast<std::ptrdiff_t>(mark_head_));
      for (Mark& m : marks_) m.offset -= head_;
      head_ = 0;
      mark_head_ = 0;
    }
    marks_.push_back({bytes_.size(), time});
  }
  bytes_.insert(bytes_.end(), b.begin(), b.end());
}

void Framer::Pending::drop_front(std::size_t n) {
  head_ += n;
  if (head_ >= bytes_.size()) {
    clear();
    return;
  }
  while (mark_head_ < marks_.size() && marks_[mark_head_].offset <= head_) {
    first_time_ = marks_[mark_head_].time;  // the new first byte came with this chunk
    ++mark_head_;
  }
}

void Framer::Pending::clear() {
  bytes_.clear();
  marks_.clear();
  head_ = 0;
  mark_head_ = 0;
}

std::unique_ptr<protocol::Framer> make_framer() {
  return std::make_unique<Framer>();
}

}  // namespace cavemap::protocol::seanet
