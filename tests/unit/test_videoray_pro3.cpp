// VideoRay Pro III: the reply and control packet layouts, the heading correction and depth
// calibration, the framer (split at every byte, resynchronisation, merged taps) and the
// decoder's every error path and plausibility check (docs/protocols/videoray.md, "Pro III").

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"
#include "framer_harness.hpp"

using namespace cavemap;
using namespace cavemap::protocol;
using namespace cavemap::protocol::videoray;
namespace p3 = cavemap::protocol::videoray::pro3;

using cavemap::test::concat;

namespace {

// docs/protocols/videoray.md, "Pro III", "Worked bytes".
const ByteVector kWorkedReply = parse_hex("28 31 02 96 00 00 02");
const ByteVector kIdleControl = parse_hex("23 31 00 00 00 00 00 00");
// Thruster currents 40, 49, 2: the reply leader inside a control packet.
const ByteVector kLeaderInControl = parse_hex("23 31 28 31 02 10 00 00");

struct Records final : RecordSink {
  std::vector<RovTelemetry> telemetry;
  void on_record(Record&& r) override { telemetry.push_back(std::get<RovTelemetry>(r)); }
};

Frame frame_at(const ByteVector& bytes, double t_s) {
  return Frame{bytes, RxTime{static_cast<std::int64_t>(t_s * 1e9), 0}};
}

ByteVector reply(int raw_heading, int raw_depth) {
  return p3::encode_reply(
      {static_cast<std::uint16_t>(raw_heading), static_cast<std::uint16_t>(raw_depth)});
}

}  // namespace

TEST(Pro3Codec, WorkedReplyDecodes) {
  auto r = p3::parse_reply(kWorkedReply);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->raw_heading, 150);
  EXPECT_EQ(r->raw_depth, 512);
  EXPECT_DOUBLE_EQ(p3::corrected_heading_deg(150, Pro3Options{}), 120.0);
  EXPECT_EQ(p3::encode_reply(*r), kWorkedReply);
  EXPECT_EQ(p3::classify_frame(kWorkedReply), p3::FrameKind::reply);
  EXPECT_EQ(p3::classify_frame(kIdleControl), p3::FrameKind::control);
  EXPECT_EQ(p3::classify_frame(parse_hex("28 31 02 68 01 00 00")), std::nullopt);  // 360
}

TEST(Pro3Codec, HeadingCorrectionIsLabustsForEveryRawValue) {
  const Pro3Options o;
  for (int raw = 0; raw <= p3::kMaxRawHeading; ++raw) {
    int h = 360 - raw;  // VR3Details.cpp, as docs/protocols/videoray.md quotes it
    if (h < 90) {
      h += 270;
    } else {
      h -= 90;
    }
    EXPECT_DOUBLE_EQ(p3::corrected_heading_deg(raw, o), h % 360) << raw;
    EXPECT_EQ(p3::raw_heading_for(p3::corrected_heading_deg(raw, o), o), raw);
  }
}

TEST(Pro3Codec, HeadingWithoutMirrorAddsTheOffset) {
  Pro3Options o;
  o.heading_mirror = false;
  o.heading_offset_deg = 10.0;
  EXPECT_DOUBLE_EQ(p3::corrected_heading_deg(355, o), 5.0);
  EXPECT_EQ(p3::raw_heading_for(5.0, o), 355);
  EXPECT_EQ(p3::raw_heading_for(9.6, o), 0);  // 359.6 rounds to 360, which is raw 0
}

TEST(Pro3Codec, DepthCalibrationAndDensity) {
  Pro3Options o;  // 10.05 mbar per count, sea water
  EXPECT_NEAR(p3::depth_m_from_raw(512, o), 512 * 1005.0 / (1025.0 * 9.80665), 1e-9);
  EXPECT_NEAR(p3::depth_m_from_raw(1, o), 0.1, 0.0002);  // the thesis's 0.1 m step
  o.water_density = kFreshWaterDensity;
  EXPECT_NEAR(p3::depth_m_from_raw(512, o), 512 * 1005.0 / (1000.0 * 9.80665), 1e-9);
  o.depth_zero_count = 12;
  EXPECT_DOUBLE_EQ(p3::depth_m_from_raw(12, o), 0.0);
  EXPECT_LT(p3::depth_m_from_raw(0, o), 0.0);  // above the calibrated surface: negative
  EXPECT_EQ(p3::raw_depth_for(p3::depth_m_from_raw(700, o), o), 700);
  EXPECT_EQ(p3::raw_depth_for(-5.0, o), 0);
  EXPECT_EQ(p3::raw_depth_for(5000.0, o), p3::kMaxRawDepth);
}

TEST(Pro3Codec, ReplyErrorsNameWhatIsWrong) {
  EXPECT_NE(p3::parse_reply(parse_hex("28 31 02 96 00 00")).error().message.find("6 bytes"),
            std::string::npos);
  EXPECT_NE(p3::parse_reply(parse_hex("28 31 03 96 00 00 02")).error().message.find("leader"),
            std::string::npos);
  EXPECT_NE(p3::parse_reply(parse_hex("29 31 02 96 00 00 02")).error().message.find("leader"),
            std::string::npos);
  EXPECT_NE(p3::parse_reply(parse_hex("28 31 02 68 01 00 02")).error().message.find("heading 360"),
            std::string::npos);
  EXPECT_NE(p3::parse_reply(parse_hex("28 31 02 96 00 00 04")).error().message.find("1024"),
            std::string::npos);
}

TEST(Pro3Codec, ControlPacketParsesAndErrorsNameWhatIsWrong) {
  auto c = p3::parse_control(parse_hex("23 31 DC 28 00 C8 01 40"));
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->port, 220);
  EXPECT_EQ(c->starboard, 40);
  EXPECT_EQ(c->lights, 200);
  EXPECT_EQ(c->bits, 0x4001);
  EXPECT_NE(p3::parse_control(parse_hex("23 31 00 00 00 00 00")).error().message.find("7 bytes"),
            std::string::npos);
  EXPECT_NE(p3::parse_control(parse_hex("23 32 00 00 00 00 00 00")).error().message.find("leader"),
            std::string::npos);
  EXPECT_NE(p3::parse_control(parse_hex("23 31 00 DD 00 00 00 00")).error().message.find("221"),
            std::string::npos);
  EXPECT_NE(p3::parse_control(parse_hex("23 31 00 00 00 C9 00 00")).error().message.find("201"),
            std::string::npos);
}

// Framer -------------------------------------------------------------------------------------

TEST(Pro3Framer, EverySplitGivesTheSameFramesAndCounts) {
  const ByteVector input = concat({parse_hex("00 28 31 FF 23"), kWorkedReply, kLeaderInControl,
                                   reply(10, 20), parse_hex("28 31 02 68 01 00 00"), kIdleControl,
                                   reply(359, 1023), parse_hex("28 31")});
  auto whole_framer = p3::make_framer();
  const auto whole = test::frame_all(*whole_framer, input);
  ASSERT_EQ(whole.frames.size(), 5u);
  EXPECT_EQ(whole.frames[0], kWorkedReply);
  EXPECT_EQ(whole.frames[1], kLeaderInControl);
  EXPECT_EQ(whole.frames[4], reply(359, 1023));
  EXPECT_EQ(whole.stats.bad_frames, 1u);  // the out-of-range reply (heading 360)
  // 5 bytes of leading garbage, the 7 of the bad reply, the 2 left at the end.
  EXPECT_EQ(whole.stats.skipped_bytes, 5u + 7u + 2u);
  test::for_every_split(p3::make_framer, input, [&](const test::FramingResult& r, std::size_t k) {
    EXPECT_EQ(r.frames, whole.frames) << "split at " << k;
    EXPECT_TRUE(test::same_stats(r.stats, whole.stats)) << "split at " << k;
  });
  auto bytewise = p3::make_framer();
  EXPECT_EQ(test::frame_in_pieces(*bytewise, input, 1).frames, whole.frames);
}

TEST(Pro3Framer, ResynchronisesOnTheLeaderAfterGarbage) {
  // A false leader whose values are out of range, overlapping a real reply.
  const ByteVector input = concat({parse_hex("28 31 02 FF"), kWorkedReply});
  auto f = p3::make_framer();
  const auto r = test::frame_all(*f, input);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0], kWorkedReply);
  EXPECT_EQ(r.stats.bad_frames, 1u);
  EXPECT_EQ(r.stats.skipped_bytes, 4u);
}

TEST(Pro3Framer, AControlPacketCarryingTheLeaderIsNotAReply) {
  const ByteVector input = concat({kLeaderInControl, kWorkedReply});
  auto f = p3::make_framer();
  const auto r = test::frame_all(*f, input);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(p3::classify_frame(r.frames[0]), p3::FrameKind::control);
  EXPECT_EQ(r.frames[1], kWorkedReply);
  EXPECT_EQ(r.stats.skipped_bytes, 0u);
}

TEST(Pro3Framer, FrameTimeIsTheChunkOfItsFirstByte) {
  auto f = p3::make_framer();
  test::FrameCollector c;
  f->feed(parse_hex("00 28 31"), RxTime{100, 1}, c);
  f->feed(parse_hex("02 96 00"), RxTime{200, 2}, c);
  f->feed(parse_hex("00 02 28 31 02 00 00"), RxTime{300, 3}, c);
  f->feed(parse_hex("00 00"), RxTime{400, 4}, c);
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.frames[0].time, (RxTime{100, 1}));
  EXPECT_EQ(c.frames[1].time, (RxTime{300, 3}));
}

TEST(Pro3Framer, ResetForgetsBufferedBytesAndKeepsCounts) {
  auto f = p3::make_framer();
  test::FrameCollector c;
  f->feed(parse_hex("77 28 31 02 96"), {}, c);
  f->reset();
  f->feed(kWorkedReply, {}, c);
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(f->stats().skipped_bytes, 1u);
  f->finish();
  EXPECT_EQ(f->stats().frames, 1u);
}

TEST(Pro3Framer, GarbageNeverBuffersMoreThanAFrame) {
  auto f = p3::make_framer();
  test::FrameCollector c;
  ByteVector junk(10000, 0x28);
  f->feed(junk, {}, c);
  EXPECT_TRUE(c.frames.empty());
  EXPECT_EQ(f->stats().skipped_bytes, 9999u);  // the last 0x28 may still start a reply
  f->finish();
  EXPECT_EQ(f->stats().skipped_bytes, 10000u);
}

// Decoder ------------------------------------------------------------------------------------

TEST(Pro3Decoder, WorkedReplyBecomesTelemetry) {
  Pro3Options o;
  o.declination_deg = -3.5;
  p3::Decoder d(o);
  Records out;
  ASSERT_TRUE(d.decode(frame_at(kWorkedReply, 1.0), out));
  ASSERT_EQ(out.telemetry.size(), 1u);
  const RovTelemetry& t = out.telemetry[0];
  EXPECT_EQ(t.source, "pro3");
  EXPECT_DOUBLE_EQ(*t.heading_mag_deg, 120.0);
  EXPECT_DOUBLE_EQ(*t.heading_true_deg, 116.5);
  EXPECT_DOUBLE_EQ(*t.declination_deg, -3.5);
  EXPECT_NEAR(*t.depth_m, 51.19, 0.005);
  EXPECT_EQ(*t.raw_heading, 150);
  EXPECT_EQ(*t.raw_depth, 512);
  EXPECT_FALSE(t.pitch_deg);  // a Pro III has no attitude sensor on this link
  EXPECT_EQ(t.time.steady_ns, 1'000'000'000);
}

TEST(Pro3Decoder, WithoutDeclinationTheTrueHeadingStaysEmpty) {
  p3::Decoder d(Pro3Options{});
  Records out;
  ASSERT_TRUE(d.decode(frame_at(kWorkedReply, 0), out));
  EXPECT_FALSE(out.telemetry[0].heading_true_deg);
  EXPECT_FALSE(out.telemetry[0].declination_deg);
}

TEST(Pro3Decoder, ErrorPathsEmitNothing) {
  p3::Decoder d(Pro3Options{});
  Records out;
  for (const char* hex :
       {"28 31 02 96 00 00", "28 31 03 96 00 00 02", "28 31 02 68 01 00 02", "28 31 02 00 00 00 04",
        "23 31 00 00 00 00 00", "23 31 FF 00 00 00 00 00", "23 31 00 00 00 C9 00 00", ""}) {
    auto r = d.decode(frame_at(parse_hex(hex), 0), out);
    EXPECT_FALSE(r) << hex;
    if (!r) {
      EXPECT_FALSE(r.error().message.empty());
    }
  }
  EXPECT_TRUE(out.telemetry.empty());
}

TEST(Pro3Decoder, ControlPacketsAreCountedAndUnansweredOnesNoticed) {
  std::vector<std::string> hooked;
  p3::Decoder d(Pro3Options{}, [&](std::string_view c) { hooked.emplace_back(c); });
  Records out;
  ASSERT_TRUE(d.decode(frame_at(kIdleControl, 0.00), out));
  ASSERT_TRUE(d.decode(frame_at(kWorkedReply, 0.01), out));
  ASSERT_TRUE(d.decode(frame_at(kIdleControl, 0.05), out));
  ASSERT_TRUE(d.decode(frame_at(kIdleControl, 0.10), out));  // the ROV missed one
  EXPECT_EQ(d.counters().control_packets, 3u);
  EXPECT_EQ(d.counters().unanswered_controls, 1u);
  EXPECT_EQ(d.counters().replies, 1u);
  EXPECT_EQ(out.telemetry.size(), 1u);
  EXPECT_EQ(std::count(hooked.begin(), hooked.end(), "unanswered_controls"), 1);
  EXPECT_EQ(std::count(hooked.begin(), hooked.end(), "control_packets"), 3);
}

TEST(Pro3Decoder, ImplausibleJumpsAreRejectedAndCounted) {
  std::vector<std::string> hooked;
  p3::Decoder d(Pro3Options{}, [&](std::string_view c) { hooked.emplace_back(c); });
  Records out;
  ASSERT_TRUE(d.decode(frame_at(reply(150, 500), 0.00), out));
  ASSERT_TRUE(d.decode(frame_at(reply(151, 501), 0.05), out));  // small: fine
  // 200 counts (about 20 m) in 50 ms.
  auto r = d.decode(frame_at(reply(151, 701), 0.10), out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("depth"), std::string::npos) << r.error().message;
  // 90° in 50 ms.
  r = d.decode(frame_at(reply(61, 501), 0.15), out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("heading"), std::string::npos) << r.error().message;
  // Back to normal: accepted against the last accepted reply.
  ASSERT_TRUE(d.decode(frame_at(reply(152, 502), 0.20), out));
  EXPECT_EQ(out.telemetry.size(), 3u);
  EXPECT_EQ(d.counters().implausible_jumps, 2u);
  EXPECT_EQ(std::count(hooked.begin(), hooked.end(), "implausible_jumps"), 2);
}

TEST(Pro3Decoder, HeadingJumpAcrossNorthIsSmall) {
  p3::Decoder d(Pro3Options{});
  Records out;
  ASSERT_TRUE(d.decode(frame_at(reply(269, 500), 0.00), out));  // 1°
  ASSERT_TRUE(d.decode(frame_at(reply(271, 500), 0.05), out));  // 359°
  EXPECT_EQ(d.counters().implausible_jumps, 0u);
}

TEST(Pro3Decoder, LongGapsAllowLargerChanges) {
  p3::Decoder d(Pro3Options{});
  Records out;
  ASSERT_TRUE(d.decode(frame_at(reply(150, 500), 0.0), out));
  // 10 m after 30 s of dropout: 1 m + 2 m/s × 30 s allows it.
  ASSERT_TRUE(d.decode(frame_at(reply(150, 600), 30.0), out));
  EXPECT_EQ(d.counters().implausible_jumps, 0u);
}

TEST(Pro3Decoder, ConsistentNewValuesAreFollowedAfterThreeReplies) {
  p3::Decoder d(Pro3Options{});
  Records out;
  // A first reply that was wrong (e.g. the tap started mid-frame and it passed the ranges).
  ASSERT_TRUE(d.decode(frame_at(reply(0, 1000), 0.00), out));
  EXPECT_FALSE(d.decode(frame_at(reply(150, 500), 0.05), out));
  EXPECT_FALSE(d.decode(frame_at(reply(150, 501), 0.10), out));
  ASSERT_TRUE(d.decode(frame_at(reply(151, 501), 0.15), out));  // the third agreeing reply
  ASSERT_TRUE(d.decode(frame_at(reply(151, 502), 0.20), out));
  EXPECT_EQ(d.counters().implausible_jumps, 2u);
  EXPECT_EQ(d.counters().reanchors, 1u);
  ASSERT_EQ(out.telemetry.size(), 3u);
  EXPECT_EQ(*out.telemetry[1].raw_depth, 501);
}

TEST(Pro3Decoder, DisagreeingOutliersDoNotReanchor) {
  p3::Decoder d(Pro3Options{});
  Records out;
  ASSERT_TRUE(d.decode(frame_at(reply(150, 500), 0.00), out));
  EXPECT_FALSE(d.decode(frame_at(reply(150, 900), 0.05), out));
  EXPECT_FALSE(d.decode(frame_at(reply(150, 100), 0.10), out));
  EXPECT_FALSE(d.decode(frame_at(reply(150, 900), 0.15), out));
  EXPECT_EQ(d.counters().reanchors, 0u);
  EXPECT_EQ(out.telemetry.size(), 1u);
}

TEST(Pro3Stream, FramerAndDecoderTogether) {
  StreamDecoder s(p3::make_framer(), std::make_unique<p3::Decoder>(Pro3Options{}));
  struct Sink final : StreamSink {
    int records = 0, errors = 0;
    void on_record(Record&&) override { ++records; }
    void on_decode_error(const Frame&, const DecodeError&) override { ++errors; }
  } sink;
  const ByteVector input = concat({kIdleControl, kWorkedReply, kIdleControl, reply(150, 900)});
  s.feed(input, {}, sink);
  s.finish();
  EXPECT_EQ(sink.records, 1);
  EXPECT_EQ(sink.errors, 1);  // the jump from 512 to 900 counts
  EXPECT_EQ(s.stats().framer.frames, 4u);
}

// Options ------------------------------------------------------------------------------------

TEST(Pro3Options, ReadsEveryKey) {
  const auto j = nlohmann::json::parse(R"({"depth_zero_count": 3, "depth_mbar_per_count": 9.5,
    "water": "fresh", "heading_mirror": false, "heading_offset_deg": 90, "declination_deg": 4.5,
    "max_depth_step_m": 2, "max_depth_rate_mps": 3, "max_heading_step_deg": 20,
    "max_turn_rate_dps": 90})");
  ConfigNode node(j, "devices.rov");
  const Pro3Options o = read_pro3_options(node);
  node.finish();
  EXPECT_EQ(o.depth_zero_count, 3.0);
  EXPECT_EQ(o.depth_mbar_per_count, 9.5);
  EXPECT_EQ(o.water_density, kFreshWaterDensity);
  EXPECT_FALSE(o.heading_mirror);
  EXPECT_EQ(o.heading_offset_deg, 90.0);
  EXPECT_EQ(o.declination_deg, 4.5);
  EXPECT_EQ(o.max_depth_step_m, 2.0);
  EXPECT_EQ(o.max_depth_rate_mps, 3.0);
  EXPECT_EQ(o.max_heading_step_deg, 20.0);
  EXPECT_EQ(o.max_turn_rate_dps, 90.0);
}

TEST(Pro3Options, WaterIsFreshSaltOrADensity) {
  const auto density = [](const char* text) {
    const auto j = nlohmann::json::parse(text);
    ConfigNode node(j, "devices.rov");
    return read_water_density(node, 0.0);
  };
  EXPECT_EQ(density(R"({"water": "salt"})"), kSeaWaterDensity);
  EXPECT_EQ(density(R"({"water": "fresh"})"), kFreshWaterDensity);
  EXPECT_EQ(density(R"({"water": 1012.5})"), 1012.5);
  EXPECT_EQ(density(R"({})"), 0.0);
  for (const char* bad : {R"({"water": "brackish"})", R"({"water": 5})", R"({"water": true})"}) {
    try {
      (void)density(bad);
      ADD_FAILURE() << bad;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("devices.rov.water"), std::string::npos) << e.what();
    }
  }
}
