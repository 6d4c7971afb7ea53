// The framer/decoder/stream contract, exercised through the test line format: any split of the
// input gives the same records, garbage is skipped and counted, errors are values.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "line_driver.hpp"

using namespace cavemap;

namespace {

struct Collect final : protocol::StreamSink {
  std::vector<std::string> lines;
  std::vector<std::string> errors;
  int frames = 0;
  void on_frame(const protocol::Frame&) override { ++frames; }
  void on_record(protocol::Record&& r) override {
    const auto& aux = std::get<protocol::SonarAux>(r);
    lines.emplace_back(aux.data.begin(), aux.data.end());
  }
  void on_decode_error(const protocol::Frame&, const protocol::DecodeError& e) override {
    errors.push_back(e.message);
  }
};

protocol::StreamDecoder make() {
  return protocol::StreamDecoder(test::make_line_framer(), test::make_line_decoder());
}

}  // namespace

TEST(StreamDecoder, EverySplitGivesTheSameRecords) {
  const std::string input = "\x01\x02hello\nBAD\nworld\n\xff";
  for (std::size_t cut = 0; cut <= input.size(); ++cut) {
    auto d = make();
    Collect c;
    d.feed(protocol::as_bytes(std::string_view(input).substr(0, cut)), {}, c);
    d.feed(protocol::as_bytes(std::string_view(input).substr(cut)), {}, c);
    d.finish();
    EXPECT_EQ(c.lines, (std::vector<std::string>{"hello", "world"})) << "cut at " << cut;
    EXPECT_EQ(c.errors, (std::vector<std::string>{"line says BAD"}));
    const auto s = d.stats();
    EXPECT_EQ(s.framer.frames, 3u);
    EXPECT_EQ(s.records, 2u);
    EXPECT_EQ(s.decode_errors, 1u);
    EXPECT_EQ(s.framer.skipped_bytes, 3u);  // \x01 \x02 \xff
  }
}

TEST(StreamDecoder, FrameTimeIsTheChunkOfTheFirstByte) {
  auto d = make();
  struct Times final : protocol::StreamSink {
    std::vector<std::int64_t> t;
    void on_record(protocol::Record&& r) override {
      t.push_back(protocol::record_time(r).steady_ns);
    }
  } sink;
  d.feed(protocol::as_bytes("ab"), {100, 1}, sink);
  d.feed(protocol::as_bytes("c\nde"), {200, 2}, sink);
  d.feed(protocol::as_bytes("\n"), {300, 3}, sink);
  EXPECT_EQ(sink.t, (std::vector<std::int64_t>{100, 200}));
}

TEST(StreamDecoder, FinishCountsTheUnfinishedTailAsSkipped) {
  auto d = make();
  Collect c;
  d.feed(protocol::as_bytes("partial"), {}, c);
  EXPECT_EQ(d.stats().framer.skipped_bytes, 0u);
  d.finish();
  EXPECT_EQ(d.stats().framer.skipped_bytes, 7u);
  EXPECT_TRUE(c.lines.empty());
}
