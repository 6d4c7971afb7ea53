#include "cavemap/protocol/nmea/framer.hpp"

#include <fmt/format.h>

namespace cavemap::protocol::nmea {
namespace {

bool is_start(std::uint8_t b) {
  return b == '$' || b == '!';
}
bool is_printable(std::uint8_t b) {
  return b >= 0x20 && b <= 0x7E;
}
int hex_value(std::uint8_t c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

std::uint8_t checksum(std::string_view body) {
  std::uint8_t x = 0;
  for (char c : body) x ^= static_cast<std::uint8_t>(c);
  return x;
}

void NmeaFramer::feed(Bytes chunk, RxTime time, FrameSink& sink) {
  for (std::uint8_t b : chunk) step(b, time, sink);
}

void NmeaFramer::start(std::uint8_t byte, RxTime time) {
  buffer_[0] = byte;
  length_ = 1;
  start_time_ = time;
  state_ = State::body;
}

void NmeaFramer::step(std::uint8_t byte, RxTime time, FrameSink& sink) {
  switch (state_) {
    case State::ground:
      if (is_start(byte)) {
        start(byte, time);
      } else {
        ++stats_.skipped_bytes;
      }
      return;
    case State::body:
      if (is_start(byte)) {
        reject(fmt::format("sentence interrupted by '{}' after {} characters",
                           static_cast<char>(byte), length_));
        start(byte, time);
      } else if (byte == '\r' || byte == '\n') {
        body_end_ = length_;
        buffer_[length_++] = byte;
        if (byte == '\n') {
          complete(sink);
        } else {
          state_ = State::after_cr;
        }
      } else if (!is_printable(byte)) {
        reject(fmt::format("non-printable byte 0x{:02X} after {} characters", byte, length_));
        step(byte, time, sink);  // pushed back: it may start nothing, but it is counted
      } else if (length_ == kMaxSentence) {
        ++stats_.overruns;
        reject(fmt::format("longer than {} characters", kMaxSentence));
        ++stats_.skipped_bytes;  // this byte; the rest of the line is skipped in ground state
      } else {
        buffer_[length_++] = byte;
      }
      return;
    case State::after_cr:
      if (byte == '\n') {
        buffer_[length_++] = byte;
        complete(sink);
      } else if (byte == '\r' && length_ < buffer_.size() - 1) {
        buffer_[length_++] = byte;
      } else {
        // A bare CR ended the sentence; this byte belongs to whatever comes next.
        complete(sink);
        step(byte, time, sink);
      }
      return;
  }
}

void NmeaFramer::complete(FrameSink& sink) {
  state_ = State::ground;
  const std::string_view text(reinterpret_cast<const char*>(buffer_.data()), body_end_);
  const std::size_t star = text.rfind('*');
  if (star == std::string_view::npos) {
    reject("no checksum ('*hh' missing)");
    return;
  }
  if (text.size() - star != 3) {
    reject(fmt::format("checksum field '{}' is not two hex digits", text.substr(star + 1)));
    return;
  }
  const int hi = hex_value(static_cast<std::uint8_t>(text[star + 1]));
  const int lo = hex_value(static_cast<std::uint8_t>(text[star + 2]));
  if (hi < 0 || lo < 0) {
    reject(fmt::format("checksum field '{}' is not two hex digits", text.substr(star + 1)));
    return;
  }
  const auto got = static_cast<std::uint8_t>(hi * 16 + lo);
  const std::uint8_t expected = checksum(text.substr(1, star - 1));
  if (got != expected) {
    reject(fmt::format("bad checksum: got {:02X}, expected {:02X}", got, expected));
    return;
  }
  ++stats_.frames;
  sink.on_frame(Frame{Bytes(buffer_.data(), length_), start_time_});
  length_ = 0;
}

void NmeaFramer::reject(std::string why) {
  ++stats_.bad_frames;
  stats_.skipped_bytes += length_;
  length_ = 0;
  state_ = State::ground;
  last_rejection_ = std::move(why);
}

void NmeaFramer::finish() {
  // A sentence cut short by the end of the stream (even one ended by a bare CR, which is only
  // known to be complete when the next byte comes) is skipped: finish() has no sink.
  stats_.skipped_bytes += length_;
  length_ = 0;
  state_ = State::ground;
}

void NmeaFramer::reset() {
  length_ = 0;
  state_ = State::ground;
}

std::unique_ptr<Framer> make_framer() {
  return std::make_unique<NmeaFramer>();
}

}  // namespace cavemap::protocol::nmea
