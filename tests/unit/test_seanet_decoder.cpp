// Decoders of head -> host messages (docs/protocols/seanet.md §2, §5, §7, §8, §11) on the
// reference's vectors, round trips through the encoders the simulated head uses, and every error
// path.

#include <gtest/gtest.h>

#include "cavemap/protocol/seanet/decoder.hpp"
#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "cavemap/protocol/seanet/replies.hpp"
#include "seanet_vectors.hpp"

using namespace cavemap::protocol;
using namespace cavemap::protocol::seanet;
namespace v = cavemap::test::seanet_vectors;

namespace {

struct CollectRecords final : RecordSink {
  std::vector<Record> records;
  void on_record(Record&& r) override { records.push_back(std::move(r)); }
};

std::string error_of_ping(const ByteVector& p, const DecoderOptions& o = {}) {
  auto r = decode_head_data(p, o);
  return r ? std::string("ok") : r.error().message;
}

SonarPing sample_ping(bool adc8, std::size_t bins) {
  SonarPing p;
  p.head_type = kHeadTypeDst;
  p.head_status = adc8 ? head_status::kAdc8 : 0;
  p.sweep_code = sweep_code::kRightLimit;
  p.hd_ctrl = static_cast<std::uint16_t>(0x2388 | (adc8 ? 1 : 0));
  p.range_scale = 200;
  p.tx_n = 0x05333333;
  p.gain = 58;
  p.slope = 115;
  p.ad_span = 135;
  p.ad_low = 34;
  p.heading_offset = 7;
  p.ad_interval = 133;
  p.left_limit = 1778;
  p.right_limit = 4622;
  p.step = 32;
  p.bearing = 4622;
  p.adc8 = adc8;
  for (std::size_t i = 0; i < bins; ++i) {
    p.intensities.push_back(static_cast<std::uint8_t>(adc8 ? i * 7 % 256 : (i % 16) * 17));
  }
  return p;
}

}  // namespace

TEST(SeanetDecoder, AliveVector) {
  auto a = decode_alive(v::bytes(v::kAlive));
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->will_send, 0x80);
  EXPECT_EQ(a->head_time_ms, 4266u);
  EXPECT_EQ(a->motor_position, 3200);
  EXPECT_EQ(a->head_inf, 0x5D);
  EXPECT_TRUE(a->has(SonarAlive::kInCentre));
  EXPECT_FALSE(a->has(SonarAlive::kCentred));
  EXPECT_TRUE(a->has(SonarAlive::kMotoring));
  EXPECT_TRUE(a->has(SonarAlive::kMotorOn));
  EXPECT_TRUE(a->has(SonarAlive::kDir));
  EXPECT_FALSE(a->has(SonarAlive::kInScan));
  EXPECT_TRUE(a->has(SonarAlive::kNoParams));
  EXPECT_FALSE(a->has(SonarAlive::kSentCfg));
  EXPECT_EQ(encode_alive(*a), v::bytes(v::kAlive));
}

TEST(SeanetDecoder, VersionVectors) {
  auto t = decode_version(v::bytes(v::kVersion));
  ASSERT_TRUE(t);
  EXPECT_EQ(t->software_version, 0x31);
  EXPECT_EQ(t->info_bits, 0x11);
  EXPECT_EQ(t->serial_number, 0x8C0D);
  EXPECT_EQ(t->program_length, 0xA883u);
  EXPECT_EQ(t->checksum, 0x883C);
  EXPECT_EQ(t->node, 2);
  EXPECT_EQ(encode_version(*t), v::bytes(v::kVersion));

  // The 2005 log's bytes 13-23 in a packet of the same header.
  ByteVector p = v::bytes("40 30 30 31 33 13 00 02 FF 0E 01 80 02");
  const ByteVector payload = v::bytes(v::kVersion2005Payload);
  p.insert(p.end(), payload.begin(), payload.end());
  p.push_back(0x0A);
  auto o = decode_version(p);
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->serial_number, 0);
  EXPECT_EQ(o->program_length, 0xB012u);
  EXPECT_EQ(o->checksum, 0x2AEB);
}

TEST(SeanetDecoder, Dst2017HeadDataHeader) {
  const ByteVector p = v::head_data_dst_2017();
  ASSERT_EQ(p.size(), 839u);
  auto r = decode_head_data(p, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->head_type, 0x11);
  EXPECT_EQ(r->head_status, 0x10);
  EXPECT_EQ(r->sweep_code, 0);
  EXPECT_EQ(r->hd_ctrl, 0x238D);
  EXPECT_EQ(r->range_scale, 500);
  EXPECT_DOUBLE_EQ(r->range_m, 50.0);
  EXPECT_EQ(r->tx_n, 0x05333333u);
  EXPECT_EQ(r->gain, 58);
  EXPECT_EQ(r->slope, 115);
  EXPECT_EQ(r->ad_span, 135);
  EXPECT_EQ(r->ad_low, 34);
  EXPECT_EQ(r->heading_offset, 0);
  EXPECT_EQ(r->ad_interval, 133);
  EXPECT_EQ(r->left_limit, 1778);
  EXPECT_EQ(r->right_limit, 4622);
  EXPECT_EQ(r->step, 32);
  EXPECT_EQ(r->bearing, 3118);
  EXPECT_TRUE(r->adc8);
  ASSERT_EQ(r->intensities.size(), 794u);
  // §15.7: the first bin is byte 44.
  EXPECT_EQ(r->intensities[0], 0x11);
  EXPECT_EQ(r->intensities[1], 0x00);
  EXPECT_EQ(r->intensities[7], 0x2C);
  // §7: 133 * 640 ns * 1500 / 2 = 6.384 cm; 794 bins = 50.69 m.
  EXPECT_NEAR(r->bin_length_m, 0.06384, 1e-9);
  EXPECT_NEAR(r->bin_length_m * 794, 50.69, 0.01);
  // Re-encoding gives the same packet.
  EXPECT_EQ(encode_head_data(*r), p);
}

TEST(SeanetDecoder, SeaKing2005HeadDataHeader) {
  const ByteVector p = v::head_data_2005();
  ASSERT_EQ(p.size(), 687u);
  auto r = decode_head_data(p, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->head_type, 0x02);
  EXPECT_EQ(r->head_status, 0x10);
  EXPECT_EQ(r->hd_ctrl, 0x230D);
  EXPECT_EQ(r->range_scale, 100);
  EXPECT_EQ(r->tx_n, 0x02999999u);
  EXPECT_EQ(r->gain, 88);
  EXPECT_EQ(r->slope, 90);
  EXPECT_EQ(r->ad_span, 149);
  EXPECT_EQ(r->ad_low, 14);
  EXPECT_EQ(r->ad_interval, 33);
  EXPECT_EQ(r->left_limit, 2400);
  EXPECT_EQ(r->right_limit, 4000);
  EXPECT_EQ(r->step, 64);
  EXPECT_EQ(r->bearing, 3328);
  EXPECT_EQ(r->intensities.size(), 642u);
  EXPECT_NEAR(r->bin_length_m, 0.01584, 1e-9);
  EXPECT_NEAR(r->bin_length_m * 642, 10.17, 0.01);
}

TEST(SeanetDecoder, SpeedOfSoundScalesTheBinLength) {
  DecoderOptions o;
  o.speed_of_sound_mps = 1450.0;
  auto r = decode_head_data(v::head_data_dst_2017(), o);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->bin_length_m, 133 * 640e-9 * 1450 / 2, 1e-12);
}

TEST(SeanetDecoder, FourBitDataInBothNibbleOrders) {
  SonarPing p = sample_ping(false, 10);
  p.intensities = {0, 17, 34, 51, 255, 238, 0, 0, 17, 255};
  const ByteVector high = encode_head_data(p, NibbleOrder::high_first);
  ASSERT_EQ(high.size(), 45u + 5u);
  EXPECT_EQ(high[44], 0x01);  // first bin in the high nibble
  EXPECT_EQ(high[46], 0xFE);
  DecoderOptions o;
  auto hr = decode_head_data(high, o);
  ASSERT_TRUE(hr) << hr.error().message;
  EXPECT_FALSE(hr->adc8);
  EXPECT_EQ(hr->intensities, p.intensities);

  const ByteVector low = encode_head_data(p, NibbleOrder::low_first);
  EXPECT_EQ(low[44], 0x10);
  o.nibble_order = NibbleOrder::low_first;
  auto lr = decode_head_data(low, o);
  ASSERT_TRUE(lr);
  EXPECT_EQ(lr->intensities, p.intensities);
  // Read in the wrong order, neighbouring bins swap: the setting matters.
  auto wrong = decode_head_data(low, DecoderOptions{});
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->intensities[0], 17);
  EXPECT_EQ(wrong->intensities[1], 0);
}

TEST(SeanetDecoder, FourBitScalingIsTimesSeventeen) {
  SonarPing p = sample_ping(false, 2);
  ByteVector packet = encode_head_data(p);
  packet[44] = 0xF0;
  auto r = decode_head_data(packet, {});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->intensities[0], 255);  // §8: 15 maps to 255, one scale with 8-bit data
  EXPECT_EQ(r->intensities[1], 0);
}

TEST(SeanetDecoder, EightBitRoundTripKeepsEveryField) {
  const SonarPing p = sample_ping(true, 300);
  auto r = decode_head_data(encode_head_data(p), {});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->intensities, p.intensities);
  EXPECT_EQ(r->hd_ctrl, p.hd_ctrl);
  EXPECT_EQ(r->sweep_code, p.sweep_code);
  EXPECT_EQ(r->heading_offset, 7);
  EXPECT_EQ(r->bearing, 4622);
  EXPECT_NEAR(r->bearing_rad() * 180 / 3.14159265358979, 259.9875, 1e-9);  // §6 "260.0"
}

TEST(SeanetDecoder, AppendedMessageSurplusIsAcceptedOnlyWithStatusBit7) {
  const SonarPing p = sample_ping(true, 20);
  const ByteVector extra = {1, 2, 3, 4};
  const ByteVector with = encode_head_data(p, NibbleOrder::high_first, extra);
  EXPECT_EQ(with[16] & head_status::kAppended, head_status::kAppended);
  auto r = decode_head_data(with, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->intensities.size(), 20u);
  ByteVector without = with;
  without[16] = static_cast<std::uint8_t>(without[16] & ~head_status::kAppended);
  EXPECT_NE(error_of_ping(without).find("no appended-message flag"), std::string::npos);
}

TEST(SeanetDecoder, HeadDataErrorsNameTheMismatch) {
  const ByteVector good = encode_head_data(sample_ping(true, 20));
  EXPECT_NE(error_of_ping(ByteVector(good.begin(), good.begin() + 30))
                .find("shorter than its 45-byte header"),
            std::string::npos);
  ByteVector total = good;
  total[13] = 99;
  EXPECT_NE(error_of_ping(total).find("total byte count 99"), std::string::npos);
  ByteVector dbytes = good;
  dbytes[42] = 200;
  EXPECT_NE(error_of_ping(dbytes).find("Dbytes 200 does not fit"), std::string::npos);
  ByteVector bearing = good;
  bearing[40] = 0x00;
  bearing[41] = 0x19;  // 6400
  EXPECT_NE(error_of_ping(bearing).find("bearing 6400 is outside 0..6399"), std::string::npos);
}

TEST(SeanetDecoder, OtherTypesAndTheirErrors) {
  // Aux data.
  const ByteVector aux = encode_aux(as_bytes("12.5m\r"));
  auto a = decode_aux(aux);
  ASSERT_TRUE(a);
  EXPECT_EQ(std::string(a->data.begin(), a->data.end()), "12.5m\r");
  ByteVector bad_aux = aux;
  bad_aux[13] = 9;
  EXPECT_NE(decode_aux(bad_aux).error().message.find("size 9 does not fit"), std::string::npos);
  EXPECT_NE(
      decode_aux(build_packet(host_fields(8), ByteVector{1})).error().message.find("no size field"),
      std::string::npos);
  // Alive and version lengths are strict.
  EXPECT_NE(decode_alive(build_packet(head_fields(4), ByteVector(3, 0)))
                .error()
                .message.find("mtAlive must be 22 bytes, got 17"),
            std::string::npos);
  EXPECT_NE(decode_version(v::bytes(v::kAlive)).error().message.find("must be 25 bytes"),
            std::string::npos);
  // BBUser: both lengths, DST detection by byte 19, duplex by byte 146.
  for (bool long_form : {false, true}) {
    auto dst = decode_bbuser(encode_bbuser(make_bbuser_payload(true, true, long_form)));
    ASSERT_TRUE(dst);
    EXPECT_TRUE(dst->is_dst);
    EXPECT_TRUE(dst->full_duplex);
    EXPECT_EQ(dst->payload.size(), (long_form ? 264u : 175u) - 14u);
    auto other = decode_bbuser(encode_bbuser(make_bbuser_payload(false, false, long_form)));
    EXPECT_FALSE(other->is_dst);
    EXPECT_FALSE(other->full_duplex);
  }
  // A BBUser too short for either fact is still kept.
  auto tiny = decode_bbuser(encode_bbuser(ByteVector(3, 0x0F)));
  ASSERT_TRUE(tiny);
  EXPECT_FALSE(tiny->is_dst);
}

TEST(SeanetDecoder, StreamDecoderDispatchesAndCountsLenientFields) {
  Decoder d;
  CollectRecords out;
  auto feed = [&](const ByteVector& p) { return d.decode(Frame{p, RxTime{5, 6}}, out); };
  EXPECT_TRUE(feed(v::bytes(v::kAlive)));
  EXPECT_TRUE(feed(v::bytes(v::kVersion)));
  EXPECT_TRUE(feed(v::head_data_dst_2017()));
  EXPECT_TRUE(feed(encode_bbuser(make_bbuser_payload(true, false))));
  EXPECT_TRUE(feed(encode_aux(as_bytes("1234mm"))));
  EXPECT_TRUE(feed(encode_other(57, ByteVector(8, 1))));  // FPGA version: opaque
  EXPECT_TRUE(feed(v::bytes(v::kReboot)));                // a host command in a tee'd capture
  ASSERT_EQ(out.records.size(), 7u);
  EXPECT_TRUE(std::holds_alternative<SonarAlive>(out.records[0]));
  EXPECT_TRUE(std::holds_alternative<SonarVersion>(out.records[1]));
  EXPECT_TRUE(std::holds_alternative<SonarPing>(out.records[2]));
  EXPECT_TRUE(std::holds_alternative<SonarBBUser>(out.records[3]));
  EXPECT_TRUE(std::holds_alternative<SonarAux>(out.records[4]));
  EXPECT_EQ(std::get<SonarOther>(out.records[5]).message_type, 57);
  EXPECT_EQ(std::get<SonarOther>(out.records[6]).message_type, 16);
  EXPECT_EQ(record_time(out.records[2]), (RxTime{5, 6}));
  EXPECT_EQ(d.counters().count_byte_unexpected, 0u);
  EXPECT_EQ(d.counters().host_commands, 1u);

  // Lenient: odd count and sequence bytes decode, and are counted.
  ByteVector odd = v::bytes(v::kAlive);
  odd[kOffCount] = 0x77;
  odd[kOffSequence] = 0x01;
  EXPECT_TRUE(feed(odd));
  EXPECT_EQ(d.counters().count_byte_unexpected, 1u);
  EXPECT_EQ(d.counters().sequence_unexpected, 1u);
  // mtHeadData's count byte 0 is normal, and so is binLen - 5.
  ByteVector hd = v::head_data_dst_2017();
  hd[kOffCount] = expected_count(read_header(hd).binary_length);
  EXPECT_TRUE(feed(hd));
  EXPECT_EQ(d.counters().count_byte_unexpected, 1u);
  // HdCtrl says 8-bit but status bit 4 says otherwise: decoded by HdCtrl, counted.
  ByteVector status = v::head_data_dst_2017();
  status[16] = 0x00;
  EXPECT_TRUE(feed(status));
  EXPECT_EQ(d.counters().adc8_status_mismatch, 1u);
  // An unusual BBUser length is counted.
  EXPECT_TRUE(feed(encode_bbuser(ByteVector(10, 0))));
  EXPECT_EQ(d.counters().bbuser_unusual_length, 1u);
  // Framing is checked again: a frame from elsewhere that is not a packet is an error.
  auto bad = feed(ByteVector{'@', '0'});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("SeaNet packet"), std::string::npos);
  // Decode errors emit nothing.
  const std::size_t before = out.records.size();
  const ByteVector broken = build_packet(head_fields(4), ByteVector(4, 0));
  EXPECT_FALSE(feed(broken));
  EXPECT_EQ(out.records.size(), before);
}

TEST(SeanetDecoder, MountingIsStampedFromTheOptions) {
  DecoderOptions o;
  o.mounting.orientation = SonarOrientation::vertical_athwartships;
  o.mounting.inverted = true;
  o.mounting.bearing_offset_deg = 90.0;
  auto r = decode_head_data(v::head_data_dst_2017(), o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->mounting, o.mounting);
  // Bearing 3118 is 82 units (4.6125 deg) left of ahead: -4.6125 deg in the head frame (the
  // mounting is applied by mapping/head_geometry.hpp, tested in test_head_geometry.cpp).
  EXPECT_NEAR(r->head_angle_rad() * 180 / 3.14159265358979, -4.6125, 1e-9);
}
