#include "cavemap/drivers/raw_driver.hpp"

namespace cavemap::drivers {
namespace {

class ChunkFramer final : public protocol::Framer {
 public:
  void feed(protocol::Bytes chunk, protocol::RxTime time, protocol::FrameSink& sink) override {
    if (chunk.empty()) return;
    ++stats_.frames;
    sink.on_frame(protocol::Frame{chunk, time});
  }
  void finish() override {}
  void reset() override {}
  [[nodiscard]] const protocol::FramerStats& stats() const override { return stats_; }

 private:
  protocol::FramerStats stats_;
};

class NullDecoder final : public protocol::FrameDecoder {
 public:
  protocol::DecodeResult decode(const protocol::Frame&, protocol::RecordSink&) override {
    return {};
  }
};

class RawDriver final : public DeviceDriver {
 public:
  explicit RawDriver(std::chrono::milliseconds silence) : silence_(silence) {}
  [[nodiscard]] std::string_view name() const override { return "raw"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override {
    return make_chunk_framer();
  }
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override {
    return make_null_decoder();
  }
  [[nodiscard]] std::chrono::milliseconds silence_timeout() const override { return silence_; }

 private:
  std::chrono::milliseconds silence_;
};

}  // namespace

std::unique_ptr<protocol::Framer> make_chunk_framer() {
  return std::make_unique<ChunkFramer>();
}
std::unique_ptr<protocol::FrameDecoder> make_null_decoder() {
  return std::make_unique<NullDecoder>();
}

DriverFactory configure_raw_driver(protocol::ConfigNode& node) {
  const auto silence = std::chrono::milliseconds(node.get_int("silence_ms", 5000, 100, 3'600'000));
  return [silence] { return std::make_unique<RawDriver>(silence); };
}

}  // namespace cavemap::drivers
