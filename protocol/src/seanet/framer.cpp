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

Framer::Framer() {
  buffer_.reserve(kMaxPacketBytes);
}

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
    if (buffer_.empty()) {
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
        buffer_.assign(rest.begin(), rest.end());
        buffer_time_ = time;
        marks_.clear();
        return;
    }
  }
}

std::size_t Framer::continue_buffered(Bytes chunk, RxTime time, FrameSink& sink) {
  std::size_t used = 0;
  for (;;) {
    const Candidate c = examine(buffer_);
    if (c.verdict == Verdict::need_more) {
      if (used == chunk.size()) return used;
      // Take only what this candidate still needs: the buffer stays within one packet.
      const std::size_t take = std::min(c.length - buffer_.size(), chunk.size() - used);
      marks_.push_back({buffer_.size(), time});
      buffer_.insert(buffer_.end(), chunk.begin() + static_cast<std::ptrdiff_t>(used),
                     chunk.begin() + static_cast<std::ptrdiff_t>(used + take));
      used += take;
      continue;
    }
    if (c.verdict == Verdict::complete) {
      ++stats_.frames;
      sink.on_frame(Frame{Bytes(buffer_.data(), c.length), buffer_time_});
      buffer_.clear();
      marks_.clear();
      return used;
    }
    // Rejected: drop the '@' and look for the next candidate among the buffered bytes.
    ++stats_.skipped_bytes;
    const std::size_t next = find_start(buffer_, 1);
    stats_.skipped_bytes += next - 1;
    if (next == buffer_.size()) {
      buffer_.clear();
      marks_.clear();
      return used;
    }
    drop_buffer_front(next);
  }
}

void Framer::drop_buffer_front(std::size_t n) {
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n));
  std::size_t keep = 0;
  for (const Mark& m : marks_) {
    if (m.offset <= n) buffer_time_ = m.time;  // the new first byte came with this chunk
  }
  for (Mark& m : marks_) {
    if (m.offset > n) marks_[keep++] = Mark{m.offset - n, m.time};
  }
  marks_.resize(keep);
}

void Framer::finish() {
  stats_.skipped_bytes += buffer_.size();
  buffer_.clear();
  marks_.clear();
}

void Framer::reset() {
  finish();
}

std::unique_ptr<protocol::Framer> make_framer() {
  return std::make_unique<Framer>();
}

}  // namespace cavemap::protocol::seanet
