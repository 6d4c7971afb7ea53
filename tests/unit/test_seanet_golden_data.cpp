// The SeaNet golden captures (tests/golden/data/seanet*/) are made from docs/protocols/seanet.md's
// byte strings and the simulator's deterministic parts. This test rebuilds every one in memory and
// checks the committed file is exactly that, so the inputs can never drift from their recipe
// (each case's .md says what it holds). CAVEMAP_REGEN_GOLDEN=1 writes them instead.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "cavemap/protocol/seanet/replies.hpp"
#include "cavemap/protocol/seanet/v4log.hpp"
#include "cavemap/sim/seanet_motor.hpp"
#include "cavemap/sim/seanet_ping.hpp"
#include "pool_scene.hpp"
#include "seanet_vectors.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace cavemap::protocol;
using namespace cavemap::protocol::seanet;
namespace v = cavemap::test::seanet_vectors;

namespace {

void append(ByteVector& out, const ByteVector& p) {
  out.insert(out.end(), p.begin(), p.end());
}

// The test program's head data (§5): its header values, bins 1..45.
ByteVector head_data_test_program() {
  SonarPing p;
  p.head_type = kHeadTypeImaging;
  p.head_status = head_status::kAdc8;
  p.hd_ctrl = 0x2301;
  p.range_scale = 60;
  p.tx_n = tx_n_for(675e3);
  p.gain = 107;
  p.slope = 125;
  p.ad_span = 50;
  p.ad_low = 44;
  p.ad_interval = 107;
  p.left_limit = 1600;
  p.right_limit = 4800;
  p.step = 16;
  p.bearing = 2688;
  for (std::uint8_t i = 1; i <= 45; ++i) p.intensities.push_back(i);
  return encode_head_data(p);
}

ByteVector reference_vectors() {
  ByteVector s;
  append(s, v::bytes(v::kAlive));
  append(s, v::bytes(v::kVersion));
  append(s, v::version_2005());
  append(s, v::head_data_dst_2017());
  append(s, v::head_data_2005());
  append(s, head_data_test_program());
  // Host commands, as a tee of both directions would hold them.
  for (auto hex :
       {v::kReboot, v::kSendVersion, v::kSendBBUser, v::kStopAlives, v::kSendDataZero,
        v::kHeadCommandMicronDriverRos, v::kHeadCommandSonia, v::kGainOnlySonia, v::kScanReverse}) {
    append(s, v::bytes(hex));
  }
  return s;
}

ByteVector garbage_and_faults() {
  ByteVector s = {0x00, 0x13, 0xFF, '@', 'x', '@', '0', '0', '@'};  // line noise, false starts
  append(s, v::bytes(v::kAlive));
  ByteVector corrupted = v::bytes(v::kAlive);  // hex length "0011" against binary 0x10
  corrupted[4] = '1';
  append(s, corrupted);
  append(s, v::bytes(v::kVersion));
  ByteVector cut = v::head_data_2005();  // a packet that lost its middle (dropped bytes)
  cut.erase(cut.begin() + 200, cut.begin() + 260);
  append(s, cut);
  append(s, v::head_data_dst_2017());
  ByteVector bad_dbytes = head_data_test_program();  // frames, but Dbytes lies: decode error
  bad_dbytes[42] = 46;
  append(s, bad_dbytes);
  ByteVector no_lf = v::bytes(v::kAlive);
  no_lf.back() = 0x0D;
  append(s, no_lf);
  append(s, head_data_test_program());
  ByteVector tail = v::head_data_dst_2017();  // capture ends mid-packet
  tail.resize(100);
  append(s, tail);
  return s;
}

ByteVector four_bit(NibbleOrder order) {
  ByteVector s;
  SonarPing p;
  p.head_type = kHeadTypeDst;
  p.hd_ctrl = 0x2386;  // cont, scanright, chan2, 4-bit
  p.range_scale = 100;
  p.tx_n = tx_n_for(650e3);
  p.gain = 84;
  p.slope = 100;
  p.ad_span = 38;  // ENSTA's 4-bit example: 12 dB span from 13 dB (§8)
  p.ad_low = 40;
  p.ad_interval = 65;
  p.step = 16;
  for (int line = 0; line < 3; ++line) {
    p.bearing = static_cast<std::uint16_t>(3200 + 16 * line);
    p.intensities.clear();
    for (int i = 0; i < 24; ++i)
      p.intensities.push_back(static_cast<std::uint8_t>((i + line) % 16 * 17));
    append(s, encode_head_data(p, order));
  }
  return s;
}

// The simulated DST's first minute, compressed: boot alives, the handshake replies, then a
// sector scan over a round pool wall (SeanetMotor + PoolScene, seed 1), 64 bins.
ByteVector sim_dst_sector() {
  ByteVector s;
  SonarAlive a;
  a.will_send = 0x80;
  a.motor_position = 3200;
  for (std::uint8_t inf : {std::uint8_t{0x5D}, std::uint8_t{0x4A}, std::uint8_t{0xCA}}) {
    a.head_time_ms += 1000;
    a.head_inf = inf;
    append(s, encode_alive(a));
  }
  append(s, v::bytes(v::kVersion));
  append(s, encode_bbuser(make_bbuser_payload(true, false)));
  append(s, encode_other(63, ByteVector(8, 0)));
  append(s, encode_other(57, ByteVector(8, 0)));
  HeadSettings settings;
  settings.range_m = 6.0;
  settings.bins = 64;
  settings.continuous = false;
  settings.left_limit_deg = -20.0;
  settings.right_limit_deg = 20.0;
  settings.step = 64;
  auto plan = plan_head_command(settings, true);
  const HeadCommand& c = plan->command;
  a.head_inf = 0x88 | 0x10;
  append(s, encode_alive(a));
  sim::SeanetMotor motor(sim::SectorTurn::dst);
  motor.configure(c, 3200);
  test::PoolScene scene;
  for (std::uint64_t i = 0; i < 12; ++i) {
    const sim::MotorStep step = motor.next();
    SonarPing p = sim::ping_for_step(c, step, kHeadTypeDst);
    p.intensities.resize(c.nbins);
    scene.render(sim::scene_request(c, step.bearing, plan->bin_length_m, i), p.intensities);
    append(s, encode_head_data(p));
  }
  return s;
}

v4log::File v4log_2005_like() {
  v4log::File f;
  f.header.log_open = 38534.416666666664;  // 2005-07-01 10:00 UTC
  f.header.log_close = 38534.41672453704;  // 5 s later
  f.settings =
      "REGEDIT4\r\n\r\n[HKEY_CURRENT_USER\\Software\\Tritech\\Seanet\\Sonar]\r\n"
      "\"Range\"=\"10\"\r\n\"Gain\"=\"35\"\r\n";
  // The 2005 head's right turn (§9): 3904, 3968, then 3968 again with the direction toggled
  // (HdCtrl 0x230D -> 0x2309), and 3904.
  int i = 0;
  for (const auto& [bearing, hd_ctrl] : {std::pair{3904, 0x0D}, std::pair{3968, 0x0D},
                                         std::pair{3968, 0x09}, std::pair{3904, 0x09}}) {
    ByteVector p = v::head_data_2005();
    p[18] = static_cast<std::uint8_t>(hd_ctrl);
    p[40] = static_cast<std::uint8_t>(bearing & 0xFF);
    p[41] = static_cast<std::uint8_t>(bearing >> 8);
    f.records.push_back({v4log::Region::scanlines, f.header.log_open + i++ * 0.094 / 86400, p});
  }
  f.records.push_back({v4log::Region::config, f.header.log_open,
                       encode_bbuser(make_bbuser_payload(false, false, true))});
  f.records.push_back({v4log::Region::config, f.header.log_open, v::version_2005()});
  return f;
}

struct Case {
  std::string path;  // under tests/golden/data/
  ByteVector bytes;
};

std::vector<Case> cases() {
  const ByteVector v4 = v4log::write(v4log_2005_like());
  // Cut 300 bytes into the third scanline record.
  const std::size_t cut = read_u32le(v4, 40) + 688 * 2 + 300;
  ByteVector truncated(v4.begin(), v4.begin() + static_cast<std::ptrdiff_t>(cut));
  ByteVector bad_magic = v4;
  std::copy_n("SeaNetV3", 8, bad_magic.begin());
  return {
      {"seanet/reference_vectors.raw", reference_vectors()},
      {"seanet/garbage_and_faults.raw", garbage_and_faults()},
      {"seanet/four_bit_high_first.raw", four_bit(NibbleOrder::high_first)},
      {"seanet/four_bit_low_first.raw", four_bit(NibbleOrder::low_first)},
      {"seanet/sim_dst_sector.raw", sim_dst_sector()},
      {"seanet-v4log/seaking_2005_like.raw", v4},
      {"seanet-v4log/truncated.raw", truncated},
      {"seanet-v4log/bad_magic.raw", bad_magic},
  };
}

}  // namespace

TEST(SeanetGoldenData, CommittedCapturesMatchTheirRecipes) {
  const bool regen = std::getenv("CAVEMAP_REGEN_GOLDEN") != nullptr &&
                     std::string(std::getenv("CAVEMAP_REGEN_GOLDEN")) == "1";
  for (const Case& c : cases()) {
    const auto path = test::source_dir() / "tests/golden/data" / c.path;
    if (regen) {
      std::ofstream out(path, std::ios::binary);
      out.write(reinterpret_cast<const char*>(c.bytes.data()),
                static_cast<std::streamsize>(c.bytes.size()));
      continue;
    }
    const std::string committed = test::read_file(path);
    ASSERT_FALSE(committed.empty()) << path << " is missing (CAVEMAP_REGEN_GOLDEN=1 makes it)";
    EXPECT_EQ(committed, std::string(as_chars(c.bytes))) << path << " differs from its recipe";
  }
}
