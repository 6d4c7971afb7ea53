// Host command encoders and parser (docs/protocols/seanet.md §1, §4) on the reference's byte
// strings, and the safety rule may_send is built on.

#include <gtest/gtest.h>

#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "seanet_vectors.hpp"

using namespace cavemap::protocol;
using namespace cavemap::protocol::seanet;
namespace v = cavemap::test::seanet_vectors;

namespace {
HeadCommand normal_form() {
  HeadCommand c;
  c.v3b = v3b::kNormal;
  return c;
}
}  // namespace

TEST(SeanetCommands, CannedPacketsMatchTheReference) {
  EXPECT_EQ(encode_reboot(), v::bytes(v::kReboot));
  EXPECT_EQ(encode_send_version(), v::bytes(v::kSendVersion));
  EXPECT_EQ(encode_send_bbuser(), v::bytes(v::kSendBBUser));
  EXPECT_EQ(encode_stop_alives(), v::bytes(v::kStopAlives));
  EXPECT_EQ(encode_send_data(0), v::bytes(v::kSendDataZero));
  EXPECT_EQ(encode_send_data(0x03B064CA), v::bytes(v::kSendDataDatasheet));
  EXPECT_EQ(encode_scan_reverse(), v::bytes(v::kScanReverse));
}

TEST(SeanetCommands, TheTwo82ByteTemplatesRoundTripByteForByte) {
  for (auto hex : {v::kHeadCommandMicronDriverRos, v::kHeadCommandSonia}) {
    const ByteVector packet = v::bytes(hex);
    ASSERT_EQ(packet.size(), 82u);
    auto parsed = parse_host_command(packet);
    ASSERT_TRUE(parsed) << parsed.error();
    const auto* cmd = std::get_if<HeadCommand>(&*parsed);
    ASSERT_NE(cmd, nullptr);
    EXPECT_EQ(encode_head_command(*cmd), packet);
    EXPECT_EQ(encode(*parsed), packet);
    EXPECT_TRUE(is_host_command(packet));
  }
}

TEST(SeanetCommands, MicronDriverRosTemplateDecodesAsTheReferenceSays) {
  auto parsed = parse_host_command(v::bytes(v::kHeadCommandMicronDriverRos));
  ASSERT_TRUE(parsed);
  const auto& c = std::get<HeadCommand>(*parsed);
  EXPECT_EQ(c.v3b, 0x1D);
  EXPECT_EQ(c.hd_ctrl, 0x2301);
  EXPECT_EQ(c.hd_type, 0x02);
  EXPECT_NEAR(frequency_of_tx_n(c.tx_n[0]), 325e3, 1.0);
  EXPECT_NEAR(frequency_of_tx_n(c.tx_n[1]), 675e3, 1.0);
  EXPECT_NEAR(frequency_of_tx_n(c.rx_n[0]), 780e3, 1.0);
  EXPECT_NEAR(frequency_of_tx_n(c.rx_n[1]), 1130e3, 1.0);
  EXPECT_EQ(c.tx_pulse_length_us, 40);
  EXPECT_EQ(c.range_scale, 60);
  EXPECT_EQ(c.left_limit, 1);
  EXPECT_EQ(c.right_limit, 6399);
  EXPECT_EQ(c.ad_span, 81);
  EXPECT_EQ(c.ad_low, 8);
  EXPECT_EQ(c.igain[0], 84);
  EXPECT_EQ(c.igain[1], 84);
  EXPECT_EQ(c.slope[0], 90);
  EXPECT_EQ(c.slope[1], 125);
  EXPECT_EQ(c.mo_time, 25);
  EXPECT_EQ(c.step, 16);
  EXPECT_EQ(c.ad_interval, 141);
  EXPECT_EQ(c.nbins, 90);
  EXPECT_EQ(c.max_ad_buf, 1000);
  EXPECT_EQ(c.lockout_us, 919);
  EXPECT_EQ(c.minor_axis, 1600);
  EXPECT_EQ(c.major_axis, 1);
  EXPECT_EQ(c.v3b_block.ad_span[0], 0x50);
  EXPECT_EQ(c.v3b_block.adv_slope[1], 125);
}

TEST(SeanetCommands, SoniaTemplateDecodesAsTheReferenceSays) {
  auto parsed = parse_host_command(v::bytes(v::kHeadCommandSonia));
  ASSERT_TRUE(parsed);
  const auto& c = std::get<HeadCommand>(*parsed);
  EXPECT_EQ(c.hd_ctrl, 0x230D);
  EXPECT_EQ(c.hd_type, 0x11);
  EXPECT_EQ(c.tx_n[0], 0x05999999u);
  EXPECT_NEAR(frequency_of_tx_n(c.tx_n[0]), 700e3, 1.0);
  EXPECT_EQ(c.tx_pulse_length_us, 50);
  EXPECT_EQ(c.range_scale, 100);
  EXPECT_EQ(c.left_limit, 2400);
  EXPECT_EQ(c.right_limit, 4000);
  EXPECT_EQ(c.ad_span, 89);
  EXPECT_EQ(c.ad_low, 63);
  EXPECT_EQ(c.igain[0], 105);
  EXPECT_EQ(c.igain[1], 100);
  EXPECT_EQ(c.slope[0], 100);
  EXPECT_EQ(c.slope[1], 0);
  EXPECT_EQ(c.step, 16);
  EXPECT_EQ(c.ad_interval, 26);
  EXPECT_EQ(c.nbins, 815);
  EXPECT_EQ(c.lockout_us, 500);
}

TEST(SeanetCommands, GainOnlyFormRoundTrips) {
  const ByteVector packet = v::bytes(v::kGainOnlySonia);
  ASSERT_EQ(packet.size(), 31u);
  auto parsed = parse_host_command(packet);
  ASSERT_TRUE(parsed) << parsed.error();
  const auto& g = std::get<GainCommand>(*parsed);
  EXPECT_EQ(g.ad_span[0], 0x5C);
  EXPECT_EQ(g.ad_span[1], 0x32);
  EXPECT_EQ(g.ad_low[0], 0x40);
  EXPECT_EQ(g.igain[0], 0x69);
  EXPECT_EQ(g.igain[1], 0x64);
  EXPECT_EQ(g.slope[0], 0x64);
  EXPECT_EQ(encode_gain_command(g), packet);
  EXPECT_TRUE(is_host_command(packet));
}

TEST(SeanetCommands, SixtySixByteFormHasTheReferencePrefix) {
  HeadCommand c;
  c.v3b = v3b::kNormal;
  c.hd_ctrl = 0x2303;
  const ByteVector p = encode_head_command(c);
  ASSERT_EQ(p.size(), 66u);
  const ByteVector prefix = v::bytes(v::kHeadCommand66Prefix);
  EXPECT_TRUE(std::equal(prefix.begin(), prefix.end(), p.begin()));
  auto parsed = parse_host_command(p);
  ASSERT_TRUE(parsed) << parsed.error();
  EXPECT_EQ(std::get<HeadCommand>(*parsed), c);
  EXPECT_TRUE(is_host_command(p));
}

TEST(SeanetCommands, FrequencyWordsMatchTheReferenceVectors) {
  EXPECT_EQ(tx_n_for(325e3), 0x02999999u);
  EXPECT_EQ(tx_n_for(675e3), 0x05666666u);
  EXPECT_EQ(tx_n_for(650e3), 0x05333333u);
  EXPECT_EQ(rx_n_for(325e3), 0x063D70A3u);  // 780 kHz
  EXPECT_EQ(rx_n_for(675e3), 0x090A3D70u);  // 1130 kHz
}

TEST(SeanetCommands, ParserNamesEveryRuleBroken) {
  auto error_of = [](const ByteVector& p) {
    auto r = parse_host_command(p);
    return r ? std::string("ok") : r.error();
  };
  EXPECT_NE(error_of({}).find("shorter than the smallest packet"), std::string::npos);
  ByteVector no_at = v::bytes(v::kReboot);
  no_at[0] = '#';
  EXPECT_NE(error_of(no_at).find("not '@'"), std::string::npos);
  ByteVector bad_hex = v::bytes(v::kReboot);
  bad_hex[2] = 'G';
  EXPECT_NE(error_of(bad_hex).find("not 4 hex digits"), std::string::npos);
  ByteVector mismatch = v::bytes(v::kReboot);
  mismatch[5] = 0x09;
  EXPECT_NE(error_of(mismatch).find("differs from binary length"), std::string::npos);
  ByteVector no_lf = v::bytes(v::kReboot);
  no_lf.back() = 0;
  EXPECT_NE(error_of(no_lf).find("not LF"), std::string::npos);
  ByteVector extra = v::bytes(v::kReboot);
  extra.push_back(0x0A);
  EXPECT_NE(error_of(extra).find("packet has 15"), std::string::npos);
  // A head reply is not a host command.
  EXPECT_NE(error_of(v::bytes(v::kAlive)).find("not a host command"), std::string::npos);
  // Wrong length for the type: an mtReBoot with a payload byte.
  EXPECT_NE(
      error_of(build_packet(host_fields(0x10), ByteVector{0})).find("mtReBoot must be 14 bytes"),
      std::string::npos);
  EXPECT_NE(
      error_of(build_packet(host_fields(0x19), ByteVector{0, 0})).find("mtSendData must be 18"),
      std::string::npos);
  // Head-command forms: a V3B byte that fits no form, and forms of the wrong length.
  EXPECT_NE(error_of(build_packet(host_fields(0x13), ByteVector{0x07})).find("V3B byte 0x07"),
            std::string::npos);
  EXPECT_NE(error_of(build_packet(host_fields(0x13), ByteVector{0x01, 0, 0})).find("V3B 0x01"),
            std::string::npos);
  EXPECT_NE(error_of(build_packet(host_fields(0x13), ByteVector{0x1D})).find("V3B 0x1D"),
            std::string::npos);
  EXPECT_NE(error_of(build_packet(host_fields(0x13), ByteVector{0x1E, 0})).find("V3B 0x1E"),
            std::string::npos);
  EXPECT_NE(error_of(build_packet(host_fields(0x13), ByteVector{0x0F, 0})).find("V3B 0x0F"),
            std::string::npos);
  EXPECT_NE(error_of(build_packet(host_fields(0x13), ByteVector{})).find("no V3B byte"),
            std::string::npos);
}

TEST(SeanetCommands, ParserIsLenientWhereRealHostsAreSloppy) {
  // §11: ACFR's 56 instead of 55, HdType decimal 11, DELPHIN2's 0xFF node byte: heads take them.
  ByteVector p = encode_head_command(normal_form());
  p[kOffCount] = 56;
  p[16] = 11;
  p[kOffNode] = 0xFF;
  EXPECT_TRUE(parse_host_command(p));
  // But cavemap itself never sends such a packet.
  EXPECT_FALSE(is_host_command(p));
}

TEST(SeanetCommands, SafetyRuleAdmitsOnlyWellFormedHostCommands) {
  for (const ByteVector& ok :
       {encode_reboot(), encode_send_version(), encode_send_bbuser(), encode_stop_alives(),
        encode_send_data(12345), encode_scan_reverse(), encode_gain_command({}),
        encode_head_command({}), encode_head_command(normal_form())}) {
    EXPECT_TRUE(is_host_command(ok)) << hex_dump(ok);
  }
  const ByteVector two = [] {
    ByteVector a = encode_reboot();
    const ByteVector b = encode_send_version();
    a.insert(a.end(), b.begin(), b.end());
    return a;
  }();
  EXPECT_FALSE(is_host_command(two));  // one packet per send
  EXPECT_FALSE(is_host_command(v::bytes(v::kAlive)));
  EXPECT_FALSE(is_host_command(as_bytes("THRUST 100\n")));
  EXPECT_FALSE(is_host_command({}));
  ByteVector from_head = encode_reboot();
  from_head[kOffTxNode] = 0x02;
  EXPECT_FALSE(is_host_command(from_head));
  ByteVector odd_seq = encode_reboot();
  odd_seq[kOffSequence] = 0x00;
  EXPECT_FALSE(is_host_command(odd_seq));
  ByteVector other_node = encode_reboot();
  other_node[kOffRxNode] = 85;  // a modem (§1): cavemap only ever talks to the sonar
  EXPECT_FALSE(is_host_command(other_node));
  ByteVector lower = encode_head_command({});  // "004C" -> "004c": valid, but not ours
  lower[4] = 'c';
  EXPECT_TRUE(parse_host_command(lower));
  EXPECT_FALSE(is_host_command(lower));
  // An otherwise valid packet of a type that is not a host command (mtFpgaErase, 41).
  EXPECT_FALSE(is_host_command(build_packet(host_fields(41), {})));
}
