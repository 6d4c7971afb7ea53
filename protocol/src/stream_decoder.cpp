#include "cavemap/protocol/common/stream_decoder.hpp"

#include <utility>

namespace cavemap::protocol {

// Counts records on their way to the caller's sink.
class StreamDecoder::CountingSink final : public RecordSink {
 public:
  CountingSink(StreamSink& inner, std::uint64_t& count) : inner_(inner), count_(count) {}
  void on_record(Record&& record) override {
    ++count_;
    inner_.on_record(std::move(record));
  }

 private:
  StreamSink& inner_;
  std::uint64_t& count_;
};

StreamDecoder::StreamDecoder(std::unique_ptr<Framer> framer, std::unique_ptr<FrameDecoder> decoder)
    : framer_(std::move(framer)), decoder_(std::move(decoder)) {}

void StreamDecoder::feed(Bytes chunk, RxTime time, StreamSink& sink) {
  sink_ = &sink;
  framer_->feed(chunk, time, *this);
  sink_ = nullptr;
}

void StreamDecoder::on_frame(const Frame& frame) {
  sink_->on_frame(frame);
  CountingSink counting(*sink_, records_);
  if (auto result = decoder_->decode(frame, counting); !result) {
    ++decode_errors_;
    sink_->on_decode_error(frame, result.error());
  }
}

StreamStats StreamDecoder::stats() const {
  return StreamStats{framer_->stats(), records_, decode_errors_};
}

}  // namespace cavemap::protocol
