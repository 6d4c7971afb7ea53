// The SeaNet framer (docs/protocols/seanet.md §1, §11): the reference's packets, split at every
// byte boundary, garbage and false starts, the bound, and the property that valid packets with
// random garbage between them are all recovered.

#include <gtest/gtest.h>

#include <random>

#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "seanet_vectors.hpp"

using namespace cavemap;
using namespace cavemap::protocol;
namespace v = cavemap::test::seanet_vectors;

namespace {

struct Collect final : FrameSink {
  std::vector<ByteVector> frames;
  std::vector<RxTime> times;
  void on_frame(const Frame& f) override {
    frames.emplace_back(f.bytes.begin(), f.bytes.end());
    times.push_back(f.time);
  }
};

ByteVector concat(std::initializer_list<ByteVector> parts) {
  ByteVector out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<ByteVector> all_vectors() {
  return {v::bytes(v::kReboot),
          v::bytes(v::kSendDataDatasheet),
          v::bytes(v::kAlive),
          v::bytes(v::kVersion),
          v::bytes(v::kHeadCommandMicronDriverRos),
          v::bytes(v::kHeadCommandSonia),
          v::bytes(v::kGainOnlySonia),
          v::bytes(v::kScanReverse),
          v::head_data_dst_2017(),
          v::head_data_2005()};
}

}  // namespace

TEST(SeanetFramer, EveryReferencePacketFramesAlone) {
  for (const ByteVector& p : all_vectors()) {
    ASSERT_TRUE(seanet::check_framing(p))
        << hex_dump(p) << ": " << seanet::check_framing(p).error();
    seanet::Framer f;
    Collect c;
    f.feed(p, RxTime{1, 2}, c);
    ASSERT_EQ(c.frames.size(), 1u) << hex_dump(p);
    EXPECT_EQ(c.frames[0], p);
    EXPECT_EQ(c.times[0], (RxTime{1, 2}));
    EXPECT_EQ(f.stats().skipped_bytes, 0u);
    EXPECT_EQ(f.stats().bad_frames, 0u);
    EXPECT_EQ(f.buffered(), 0u);
  }
}

TEST(SeanetFramer, SplitAtEveryByteBoundary) {
  const ByteVector stream = concat(
      {v::bytes(v::kAlive), v::head_data_dst_2017(), v::bytes(v::kVersion), v::head_data_2005()});
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    seanet::Framer f;
    Collect c;
    f.feed(Bytes(stream).first(cut), RxTime{10, 10}, c);
    f.feed(Bytes(stream).subspan(cut), RxTime{20, 20}, c);
    f.finish();
    ASSERT_EQ(c.frames.size(), 4u) << "cut at " << cut;
    EXPECT_EQ(c.frames[1], v::head_data_dst_2017());
    EXPECT_EQ(f.stats().skipped_bytes, 0u) << "cut at " << cut;
    EXPECT_LE(f.buffered(), seanet::kMaxPacketBytes);
    // A frame's time is that of the chunk holding its first byte.
    EXPECT_EQ(c.times[0].steady_ns, cut > 0 ? 10 : 20);
  }
}

TEST(SeanetFramer, OneByteChunksAnd104ByteChunks) {
  // The 2017 stream came through a serial-to-UDP bridge in 104-byte chunks (§12).
  const ByteVector stream = concat(
      {v::head_data_dst_2017(), v::head_data_dst_2017(), v::bytes(v::kAlive), v::head_data_2005()});
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{104}}) {
    seanet::Framer f;
    Collect c;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      f.feed(Bytes(stream).subspan(i, std::min(chunk, stream.size() - i)),
             RxTime{static_cast<std::int64_t>(i), 0}, c);
    }
    ASSERT_EQ(c.frames.size(), 4u) << chunk;
    EXPECT_EQ(c.frames[3], v::head_data_2005());
    EXPECT_EQ(f.stats().frames, 4u);
    // Chunk times: the first byte of the second packet (offset 839) came in chunk 839/chunk.
    EXPECT_EQ(c.times[1].steady_ns, static_cast<std::int64_t>(839 / chunk * chunk));
  }
}

TEST(SeanetFramer, GarbageBeforeBetweenAndAfterIsSkippedAndCounted) {
  const ByteVector garbage = {0x00, 0xFF, 0x0A, '@', 'Z', '@', '0', '0', 0x13};
  const ByteVector stream =
      concat({garbage, v::bytes(v::kAlive), garbage, v::bytes(v::kVersion), garbage});
  seanet::Framer f;
  Collect c;
  f.feed(stream, {}, c);
  f.finish();
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(f.stats().skipped_bytes, 3 * garbage.size());
  EXPECT_EQ(f.stats().frames, 2u);
}

TEST(SeanetFramer, HexCaseIsAcceptedEitherWay) {
  ByteVector lower = v::bytes(v::kHeadCommandSonia);  // "004C" -> "004c"
  ASSERT_EQ(lower[4], 'C');
  lower[4] = 'c';
  seanet::Framer f;
  Collect c;
  f.feed(lower, {}, c);
  ASSERT_EQ(c.frames.size(), 1u);
}

TEST(SeanetFramer, HexBinaryMismatchIsABadFrameAndResyncFindsTheNextPacket) {
  ByteVector bad = v::bytes(v::kAlive);
  bad[4] = '1';  // "0011" against binary 0x10
  const ByteVector stream = concat({bad, v::bytes(v::kVersion)});
  seanet::Framer f;
  Collect c;
  f.feed(stream, {}, c);
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], v::bytes(v::kVersion));
  EXPECT_EQ(f.stats().bad_frames, 1u);
  EXPECT_EQ(f.stats().skipped_bytes, bad.size());
}

TEST(SeanetFramer, MissingLineFeedIsABadFrame) {
  ByteVector bad = v::bytes(v::kAlive);
  bad.back() = 0x0D;
  seanet::Framer f;
  Collect c;
  f.feed(concat({bad, v::bytes(v::kAlive)}), {}, c);
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(f.stats().bad_frames, 1u);
}

TEST(SeanetFramer, BinaryLengthBelowTheHeaderIsRejected) {
  // "0007" / 07 00: a packet that would end inside its own header.
  const ByteVector bad = v::bytes("40 30 30 30 37 07 00 FF 02 02 10 80 0A");
  seanet::Framer f;
  Collect c;
  f.feed(bad, {}, c);
  f.finish();
  EXPECT_TRUE(c.frames.empty());
  EXPECT_EQ(f.stats().bad_frames, 1u);
  EXPECT_EQ(f.stats().skipped_bytes, bad.size());
}

TEST(SeanetFramer, OversizedLengthIsAnOverrunAndNothingIsBuffered) {
  // Consistent hex and binary lengths of 0x1000 (a 4102-byte packet): over the bound.
  const ByteVector big = v::bytes("40 31 30 30 30 00 10 02 FF 00 02 80 02");
  seanet::Framer f;
  Collect c;
  f.feed(big, {}, c);
  EXPECT_EQ(f.stats().overruns, 1u);
  EXPECT_EQ(f.buffered(), 0u);
  // The largest allowed packet (4096 bytes) is accepted.
  ByteVector max_packet = seanet::build_packet(seanet::head_fields(2), ByteVector(4096 - 14, 0x40));
  ASSERT_EQ(max_packet.size(), 4096u);
  f.feed(max_packet, {}, c);
  ASSERT_EQ(c.frames.size(), 1u);
}

TEST(SeanetFramer, FalseStartInsideHeadDataDoesNotHideTheNextPacket) {
  // '@' is intensity 64: a truncated packet full of '@'s, then a good one.
  ByteVector cut = v::head_data_dst_2017();
  cut.resize(300);
  std::fill(cut.begin() + 50, cut.end(), std::uint8_t{'@'});
  const ByteVector stream = concat({cut, v::head_data_2005(), v::bytes(v::kAlive)});
  for (std::size_t chunk : {std::size_t{1}, std::size_t{64}, stream.size()}) {
    seanet::Framer f;
    Collect c;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      f.feed(Bytes(stream).subspan(i, std::min(chunk, stream.size() - i)), {}, c);
    }
    ASSERT_EQ(c.frames.size(), 2u) << chunk;
    EXPECT_EQ(c.frames[0], v::head_data_2005());
    EXPECT_EQ(f.stats().skipped_bytes, cut.size());
  }
}

TEST(SeanetFramer, PacketsInsideAFalseStartThatStraddlesChunksAreAllRecovered) {
  // A false start with consistent lengths (0x0200: a 518-byte "packet") whose LF check fails,
  // holding three real packets inside its span, fed so that it straddles chunks.
  ByteVector stream = v::bytes("40 30 32 30 30 00 02");
  const ByteVector inner =
      concat({v::bytes(v::kAlive), v::bytes(v::kVersion), v::bytes(v::kAlive)});
  stream.insert(stream.end(), inner.begin(), inner.end());
  stream.resize(600, 0x11);  // no LF at byte 517
  stream.insert(stream.end(), inner.begin(), inner.end());
  for (std::size_t chunk : {std::size_t{1}, std::size_t{5}, std::size_t{64}, stream.size()}) {
    seanet::Framer f;
    Collect c;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      f.feed(Bytes(stream).subspan(i, std::min(chunk, stream.size() - i)), {}, c);
    }
    f.finish();
    EXPECT_EQ(c.frames.size(), 6u) << chunk;
    EXPECT_EQ(f.stats().bad_frames, 1u) << chunk;
    std::uint64_t frame_bytes = 0;
    for (const auto& fr : c.frames) frame_bytes += fr.size();
    EXPECT_EQ(frame_bytes + f.stats().skipped_bytes, stream.size()) << chunk;
  }
}

TEST(SeanetFramer, TruncatedTailCountsAsSkippedAtFinishAndResetForgets) {
  const ByteVector p = v::head_data_dst_2017();
  seanet::Framer f;
  Collect c;
  f.feed(Bytes(p).first(500), {}, c);
  EXPECT_EQ(f.buffered(), 500u);
  f.finish();
  EXPECT_EQ(f.buffered(), 0u);
  EXPECT_EQ(f.stats().skipped_bytes, 500u);
  f.feed(Bytes(p).first(100), {}, c);
  f.reset();
  EXPECT_EQ(f.stats().skipped_bytes, 600u);
  f.feed(p, {}, c);
  EXPECT_EQ(c.frames.size(), 1u);
}

TEST(SeanetFramer, PropertyValidPacketsWithRandomGarbageBetweenAreAllRecovered) {
  std::mt19937_64 rng(20240611);
  const std::vector<ByteVector> pool = all_vectors();
  for (int round = 0; round < 40; ++round) {
    ByteVector stream;
    std::vector<ByteVector> sent;
    for (int i = 0; i < 30; ++i) {
      const std::size_t gap = rng() % 40;
      for (std::size_t g = 0; g < gap; ++g) {
        // Garbage without '@': every byte of it must be skipped, none may hide a packet.
        std::uint8_t b = static_cast<std::uint8_t>(rng());
        if (b == '@') b = 0x41;
        stream.push_back(b);
      }
      const ByteVector& p = pool[rng() % pool.size()];
      stream.insert(stream.end(), p.begin(), p.end());
      sent.push_back(p);
    }
    seanet::Framer f;
    Collect c;
    std::size_t i = 0;
    while (i < stream.size()) {
      const std::size_t n = 1 + rng() % 300;
      f.feed(Bytes(stream).subspan(i, std::min(n, stream.size() - i)), {}, c);
      i += n;
    }
    f.finish();
    ASSERT_EQ(c.frames, sent) << "round " << round;
  }
}

TEST(SeanetFramer, PropertyGarbageWithFalseStartsLosesNoPacket) {
  // Garbage rich in '@' and hex digits: false starts everywhere, yet every packet survives
  // (a false start can only swallow a packet if its lengths and LF all agree by chance).
  std::mt19937_64 rng(7);
  const std::vector<ByteVector> pool = all_vectors();
  std::size_t recovered = 0, total = 0;
  for (int round = 0; round < 20; ++round) {
    ByteVector stream;
    std::vector<ByteVector> sent;
    for (int i = 0; i < 30; ++i) {
      const std::size_t gap = rng() % 20;
      for (std::size_t g = 0; g < gap; ++g) {
        const auto r = rng();
        stream.push_back((r & 3) == 0   ? std::uint8_t{'@'}
                         : (r & 3) == 1 ? static_cast<std::uint8_t>("0123456789ABCDEF"[r >> 60])
                                        : static_cast<std::uint8_t>(r >> 8));
      }
      const ByteVector& p = pool[rng() % pool.size()];
      stream.insert(stream.end(), p.begin(), p.end());
      sent.push_back(p);
    }
    // Whole, and in random chunks: a false start that straddles chunks is rescanned from the
    // buffer, and the packets it had swallowed must all come out of it.
    for (const bool chunked : {false, true}) {
      seanet::Framer f;
      Collect c;
      std::uint64_t frame_bytes = 0;
      std::size_t i = 0;
      while (i < stream.size()) {
        const std::size_t n = chunked ? 1 + rng() % 200 : stream.size();
        f.feed(Bytes(stream).subspan(i, std::min(n, stream.size() - i)), {}, c);
        i += n;
      }
      f.finish();
      for (const auto& fr : c.frames) frame_bytes += fr.size();
      total += sent.size();
      recovered += c.frames.size();
      EXPECT_EQ(c.frames, sent) << "round " << round << (chunked ? " chunked" : "");
      // Every byte is accounted for: in a frame, or skipped.
      EXPECT_EQ(frame_bytes + f.stats().skipped_bytes, stream.size());
    }
  }
  EXPECT_EQ(recovered, total);
}
