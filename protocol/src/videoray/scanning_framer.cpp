#include "scanning_framer.hpp"

namespace cavemap::protocol::videoray {

void ScanningFramer::feed(Bytes chunk, RxTime time, FrameSink& sink) {
  if (chunk.empty()) return;
  chunk_times_.emplace_back(buffer_offset_ + buffer_.size(), time);
  buffer_.insert(buffer_.end(), chunk.begin(), chunk.end());
  scan(sink);
}

void ScanningFramer::finish() {
  // No more bytes will come: whatever still waits can never complete. (A frame hidden behind
  // the first byte of an incomplete candidate could only be found by a rescan, and finish()
  // has no sink to deliver it to: the bytes count as skipped, as the interface says.)
  stats_.skipped_bytes += buffer_.size() - start_;
  reset();
}

void ScanningFramer::reset() {
  buffer_.clear();
  start_ = 0;
  chunk_times_.clear();
  buffer_offset_ = 0;
}

RxTime ScanningFramer::time_of(std::size_t index) const {
  const std::uint64_t absolute = buffer_offset_ + index;
  RxTime t;
  for (const auto& [offset, time] : chunk_times_) {
    if (offset > absolute) break;
    t = time;
  }
  return t;
}

void ScanningFramer::scan(FrameSink& sink) {
  while (start_ < buffer_.size()) {
    const Bytes candidate(buffer_.data() + start_, buffer_.size() - start_);
    const Verdict v = classify(candidate);
    if (v.kind == Verdict::Kind::need_more) break;
    if (v.kind == Verdict::Kind::frame) {
      ++stats_.frames;
      sink.on_frame(Frame{candidate.first(v.size), time_of(start_)});
      start_ += v.size;
      continue;
    }
    if (v.kind == Verdict::Kind::bad) ++stats_.bad_frames;
    if (v.kind == Verdict::Kind::overrun) ++stats_.overruns;
    ++stats_.skipped_bytes;  // the first byte only: the rest is examined again
    ++start_;
  }
  // Drop what was consumed; what remains is shorter than one frame of the format.
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
  buffer_offset_ += start_;
  start_ = 0;
  while (chunk_times_.size() > 1 && chunk_times_[1].first <= buffer_offset_) {
    chunk_times_.pop_front();
  }
  if (buffer_.empty()) chunk_times_.clear();
}

}  // namespace cavemap::protocol::videoray
