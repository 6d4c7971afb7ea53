#include "cavemap/drivers/raw_driver.hpp"

#include "cavemap/protocol/common/config_keys.hpp"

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

struct RawOptions {
  std::chrono::milliseconds silence{5000};  // no bytes for this long: "silent"
};

const protocol::ConfigKeys<RawOptions>& raw_keys() {
  static const protocol::ConfigKeys<RawOptions> keys = {
      protocol::key("silence_ms", &RawOptions::silence, 100, 3'600'000),
  };
  return keys;
}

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
  RawOptions o;
  read_keys(node, raw_keys(), o);
  return [silence = o.silence] { return std::make_unique<RawDriver>(silence); };
}

protocol::KeyDefaults raw_driver_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", raw_keys());
  return out;
}

}  // namespace cavemap::drivers
