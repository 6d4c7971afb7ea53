#include "cavemap/protocol/seanet/wire_format.hpp"

#include <deque>
#include <string>

#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/protocol/seanet/options.hpp"
#include "cavemap/protocol/seanet/v4log.hpp"

namespace cavemap::protocol::seanet {

// What the V4LOG framer tells its decoder: reader errors, in order.
struct V4LogChannel {
  std::deque<std::string> errors;
};

namespace {

class V4LogFramer final : public protocol::Framer, private v4log::Sink {
 public:
  explicit V4LogFramer(std::shared_ptr<V4LogChannel> channel) : channel_(std::move(channel)) {}

  void feed(Bytes chunk, RxTime, FrameSink& sink) override {
    if (parser_.failed()) {
      stats_.skipped_bytes += chunk.size();
      return;
    }
    sink_ = &sink;
    auto ok = parser_.feed(chunk, *this);
    sink_ = nullptr;
    if (!ok) {
      // Everything from the bad element on is skipped (all of it when the header is bad); the
      // message goes out as a decode error.
      const std::uint64_t from = parser_.header() ? ok.error().offset : 0;
      stats_.skipped_bytes += parser_.summary().bytes - from;
      channel_->errors.push_back(ok.error().message);
      sink.on_frame(Frame{Bytes{}, RxTime{}});
    }
  }

  void finish() override {
    if (finished_ || parser_.failed()) return;
    finished_ = true;
    auto summary = parser_.finish();
    if (!summary) {
      ++stats_.bad_frames;
      stats_.skipped_bytes += parser_.summary().bytes - summary.error().offset;
      log::get("sonar")->warn("{}", summary.error().message);
      return;
    }
    for (const std::string& note : summary->notes) log::get("sonar")->info("V4LOG: {}", note);
  }

  void reset() override {}  // a file has no reconnects
  [[nodiscard]] const FramerStats& stats() const override { return stats_; }

 private:
  void on_record(const v4log::Record& r) override {
    ++stats_.frames;
    sink_->on_frame(Frame{r.packet, r.time});
  }

  std::shared_ptr<V4LogChannel> channel_;
  v4log::Parser parser_;
  FrameSink* sink_ = nullptr;
  FramerStats stats_;
  bool finished_ = false;
};

class V4LogDecoder final : public FrameDecoder {
 public:
  V4LogDecoder(std::shared_ptr<V4LogChannel> channel, DecoderOptions options)
      : channel_(std::move(channel)), decoder_(options) {}

  DecodeResult decode(const Frame& frame, RecordSink& out) override {
    if (frame.bytes.empty() && !channel_->errors.empty()) {
      DecodeError e{std::move(channel_->errors.front())};
      channel_->errors.pop_front();
      return tl::unexpected(std::move(e));
    }
    return decoder_.decode(frame, out);
  }

 private:
  std::shared_ptr<V4LogChannel> channel_;
  Decoder decoder_;
};

}  // namespace

V4LogPair make_v4log_pair(DecoderOptions options) {
  auto channel = std::make_shared<V4LogChannel>();
  return {std::make_unique<V4LogFramer>(channel), std::make_unique<V4LogDecoder>(channel, options)};
}

std::unique_ptr<StreamDecoder> make_stream_decoder(ConfigNode& options) {
  return std::make_unique<StreamDecoder>(make_framer(),
                                         std::make_unique<Decoder>(read_decoder_options(options)));
}

std::unique_ptr<StreamDecoder> make_v4log_stream_decoder(ConfigNode& options) {
  V4LogPair pair = make_v4log_pair(read_decoder_options(options));
  return std::make_unique<StreamDecoder>(std::move(pair.framer), std::move(pair.decoder));
}

}  // namespace cavemap::protocol::seanet
