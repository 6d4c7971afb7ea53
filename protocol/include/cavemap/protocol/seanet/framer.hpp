#pragma once
// The SeaNet framer (seanet.md §1 "Resynchronisation", §11).
//
// Strict where framing is decided: a candidate starts at '@', its 4 hex digits (either case)
// must equal the u16 LE binary length, the packet (binary length + 6) must fit the 4 KiB bound,
// and byte binary length + 5 must be LF. Any failed check drops the one '@' byte and scanning
// resumes right after it, so a packet hidden behind a false start is still found ('@' is also
// the intensity 64 and is everywhere inside head data). Lenient on everything else (count,
// sequence and node bytes, the head type): those are the decoder's business.
//
// Counting: skipped_bytes are bytes in no delivered frame; bad_frames are candidates whose
// hex length was readable but wrong (hex != binary, binary < 8, or no LF where the length says);
// overruns are candidates whose consistent length exceeds the bound. An '@' followed by a
// non-hex digit is ordinary data, only skipped.
//
// Complete packets inside a chunk are delivered without copying; only a packet that straddles
// chunks is buffered, and the buffer never exceeds kMaxPacketBytes.

#include <memory>
#include <vector>

#include "cavemap/protocol/common/framer.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::protocol::seanet {

class Framer final : public protocol::Framer {
 public:
  Framer();
  void feed(Bytes chunk, RxTime time, FrameSink& sink) override;
  void finish() override;
  void reset() override;
  [[nodiscard]] const FramerStats& stats() const override { return stats_; }

  // Bytes held for a packet that straddles chunks (at most kMaxPacketBytes).
  [[nodiscard]] std::size_t buffered() const { return buffer_.size(); }

 private:
  enum class Verdict { complete, reject, need_more };
  struct Candidate {
    Verdict verdict;
    std::size_t length;  // complete: the packet length; need_more: bytes needed in total
  };
  // `data` starts with '@'.
  Candidate examine(Bytes data);
  // Works through the chunk with nothing buffered; buffers a straddling candidate.
  void scan_direct(Bytes chunk, RxTime time, FrameSink& sink);
  // Completes or rejects the buffered candidate with bytes from `chunk`; returns what was used.
  std::size_t continue_buffered(Bytes chunk, RxTime time, FrameSink& sink);
  void drop_buffer_front(std::size_t n);

  struct Mark {
    std::size_t offset;  // where this chunk's bytes start in buffer_
    RxTime time;
  };
  std::vector<std::uint8_t> buffer_;
  RxTime buffer_time_{};     // receive time of buffer_[0]
  std::vector<Mark> marks_;  // later chunks in the buffer, in order
  FramerStats stats_;
};

[[nodiscard]] std::unique_ptr<protocol::Framer> make_framer();

}  // namespace cavemap::protocol::seanet
