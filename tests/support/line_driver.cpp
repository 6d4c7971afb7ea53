#include "line_driver.hpp"

#include <string>

namespace cavemap::test {
namespace {

constexpr std::size_t kMaxLine = 64;

class LineFramer final : public protocol::Framer {
 public:
  void feed(protocol::Bytes chunk, protocol::RxTime time, protocol::FrameSink& sink) override {
    for (std::uint8_t b : chunk) {
      if (buffer_.empty()) first_ = time;
      if (b == '\n') {
        if (!buffer_.empty()) {
          buffer_.push_back(b);
          ++stats_.frames;
          sink.on_frame(protocol::Frame{buffer_, first_});
        } else {
          ++stats_.skipped_bytes;
        }
        buffer_.clear();
      } else if (b < 0x20 || b > 0x7E) {
        stats_.skipped_bytes += buffer_.size() + 1;
        if (!buffer_.empty()) ++stats_.bad_frames;
        buffer_.clear();
      } else if (buffer_.size() >= kMaxLine) {
        stats_.skipped_bytes += buffer_.size();
        ++stats_.overruns;
        buffer_.assign(1, b);
        first_ = time;
      } else {
        buffer_.push_back(b);
      }
    }
  }
  void finish() override {
    stats_.skipped_bytes += buffer_.size();
    buffer_.clear();
  }
  void reset() override { buffer_.clear(); }
  [[nodiscard]] const protocol::FramerStats& stats() const override { return stats_; }

 private:
  protocol::ByteVector buffer_;
  protocol::RxTime first_;
  protocol::FramerStats stats_;
};

class LineDecoder final : public protocol::FrameDecoder {
 public:
  protocol::DecodeResult decode(const protocol::Frame& frame, protocol::RecordSink& out) override {
    std::string text(protocol::as_chars(frame.bytes));
    text.pop_back();  // the LF
    if (text == "BAD") return tl::unexpected(protocol::DecodeError{"line says BAD"});
    protocol::SonarAux aux;
    aux.time = frame.time;
    aux.data.assign(text.begin(), text.end());
    out.on_record(std::move(aux));
    return {};
  }
};

}  // namespace

std::unique_ptr<protocol::Framer> make_line_framer() {
  return std::make_unique<LineFramer>();
}
std::unique_ptr<protocol::FrameDecoder> make_line_decoder() {
  return std::make_unique<LineDecoder>();
}

void LineDriver::on_record(protocol::Record& record, drivers::DriverContext& ctx) {
  const auto* aux = std::get_if<protocol::SonarAux>(&record);
  if (aux != nullptr && std::string(aux->data.begin(), aux->data.end()) == "PING") {
    const std::string pong = "PONG\n";
    ctx.send(protocol::ByteVector(pong.begin(), pong.end()));
  }
  ctx.set_state(protocol::DeviceState::streaming, "lines arriving");
}

bool LineDriver::may_send(protocol::Bytes bytes) const {
  // Only the answer to PING, and test lines starting "OUT": anything else is refused.
  const std::string_view s = protocol::as_chars(bytes);
  return s == "PONG\n" || s.starts_with("OUT");
}

}  // namespace cavemap::test
