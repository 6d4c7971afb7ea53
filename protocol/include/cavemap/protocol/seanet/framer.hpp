#pragma once
// The SeaNet framer (docs/protocols/seanet.md §1 "Resynchronisation", §11).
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
  [[nodiscard]] std::size_t buffered() const { return pending_.size(); }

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

  // The bytes of a straddling candidate and of what follows it, with the receive time of each
  // chunk they came in. Dropping from the front moves an index (so rescanning after a false
  // start is linear); the dead prefix is compacted away once it outgrows the live bytes.
  class Pending {
   public:
    [[nodiscard]] Bytes live() const { return Bytes(bytes_).subspan(head_); }
    [[nodiscard]] std::size_t size() const { return bytes_.size() - head_; }
    [[nodiscard]] bool empty() const { return size() == 0; }
    [[nodiscard]] RxTime first_time() const { return first_time_; }
    void append(Bytes b, RxTime time);
    void drop_front(std::size_t n);
    void clear();

   private:
    struct Mark {
      std::size_t offset;  // index in bytes_ where this chunk's bytes start
      RxTime time;
    };
    std::vector<std::uint8_t> bytes_;
    std::size_t head_ = 0;
    RxTime first_time_{};      // receive time of live()[0]
    std::vector<Mark> marks_;  // later chunks, in order, from mark_head_
    std::size_t mark_head_ = 0;
  };
  Pending pending_;
  FramerStats stats_;
};

[[nodiscard]] std::unique_ptr<protocol::Framer> make_framer();

}  // namespace cavemap::protocol::seanet
