// The NMEA GPS and Smart Tether drivers against their simulators on pseudo-terminals: baud
// hunting, fixes, magnetic variation, loss of fix, checksum errors, unplug and replug, both
// tether modes and their frames.

#include <gtest/gtest.h>

#include <cmath>

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/sim/gps_receiver.hpp"
#include "cavemap/sim/smart_tether.hpp"
#include "device_harness.hpp"
#include "trajectories.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using nlohmann::json;
using protocol::DeviceState;

namespace {

constexpr double kLat = 20.5;
constexpr double kLon = -87.2;
constexpr double kMetresPerDegree = 111'320.0;

struct GpsPty : testing::Test {
  test::TempDir dir;
  test::DeviceHarness h;
  std::unique_ptr<sim::SimGpsReceiver> gps;

  void make_gps(sim::GpsReceiverOptions o) {
    o.link = dir / "gps";
    auto g = sim::SimGpsReceiver::create(h.io, o, test::anchored_boat(kLat, kLon, 30.0));
    ASSERT_TRUE(g) << g.error().message();
    gps = std::move(*g);
    gps->start();
  }
  json section(json extra = json::object()) {
    json j = {{"path", (dir / "gps").string()}, {"hunt_window_ms", 700}, {"silence_ms", 1500}};
    j.update(extra);
    return j;
  }
  std::vector<protocol::GnssFix> valid_fixes() const {
    std::vector<protocol::GnssFix> out;
    for (const auto& f : h.all<protocol::GnssFix>()) {
      if (f.valid) out.push_back(f);
    }
    return out;
  }
};

}  // namespace

TEST_F(GpsPty, UbloxAt9600IsFoundByHuntingFrom4800) {
  sim::GpsReceiverOptions o;
  o.model = sim::GpsModel::ublox;
  o.baud = 9600;
  o.magvar_deg = -4.5;  // 1 Hz: a u-blox's full set nearly fills a second at 9600 baud
  make_gps(o);
  h.start("gps", section({{"baud", 4800}}), "nmea-gps");
  ASSERT_TRUE(h.wait([&] { return valid_fixes().size() >= 9; }, 20s))
      << "state " << protocol::to_string(h.session->state()) << ": " << h.session->status().message;
  EXPECT_EQ(h.session->state(), DeviceState::streaming);
  EXPECT_GE(h.counter("baud_changes"), 1u);
  EXPECT_GT(gps->line().garbled_bytes(), 0u);  // what it heard at 4800 was noise
  EXPECT_EQ(gps->line().host_baud(), 9600u);
  // The u-blox set: RMC, VTG, GGA, GSA x2, GSV, GLL; talker GN.
  const auto fixes = valid_fixes();
  bool rmc = false, gga = false, gll = false;
  for (const auto& f : fixes) {
    EXPECT_EQ(f.talker, "GN");
    rmc |= f.sentence == "RMC";
    gga |= f.sentence == "GGA";
    gll |= f.sentence == "GLL";
    // Within 5 sigma of the drift around the anchored boat (plus its metre of swing).
    EXPECT_NEAR(*f.lat_deg, kLat, (5 * 1.5 + 2.0) / kMetresPerDegree);
    if (f.sentence == "RMC") {
      ASSERT_TRUE(f.magvar_deg);
      EXPECT_DOUBLE_EQ(*f.magvar_deg, -4.5);
      EXPECT_EQ(f.date, (protocol::UtcDate{2024, 3, 11}));
    }
    if (f.sentence == "GGA") {
      EXPECT_TRUE(f.date);  // carried from RMC
    }
  }
  EXPECT_TRUE(rmc && gga && gll);
  EXPECT_GT(h.count<protocol::GnssDop>(), 0u);
  EXPECT_GT(h.count<protocol::GnssSatellites>(), 0u);
  EXPECT_GT(h.count<protocol::GnssVelocity>(), 0u);
  EXPECT_EQ(h.session->status().writes_refused, 0u);
  EXPECT_EQ(h.session->status().bytes_out, 0u);  // a listener never writes
}

TEST_F(GpsPty, SirfWithChecksumErrorsAndLossOfFix) {
  sim::GpsReceiverOptions o;
  o.model = sim::GpsModel::sirf;
  o.baud = 4800;
  o.period = 500ms;  // GGA, GSA, RMC take 0.43 s at 4800; GSV epochs overflow and are dropped
  o.checksum_error_rate = 0.25;
  make_gps(o);
  h.start("gps", section(), "nmea-gps");
  ASSERT_TRUE(h.wait([&] { return valid_fixes().size() >= 6; }, 10s));
  EXPECT_EQ(h.counter("baud_changes"), 0u);  // 4800 is where the hunt starts
  gps->set_fix(false);
  ASSERT_TRUE(h.wait([&] { return h.counter("fix_lost") >= 1; }, 5s));
  const std::size_t lost_at = h.records.size();
  ASSERT_TRUE(h.wait([&] { return h.records.size() > lost_at + 8; }, 5s));
  for (std::size_t i = lost_at; i < h.records.size(); ++i) {
    if (const auto* f = std::get_if<protocol::GnssFix>(&h.records[i])) {
      EXPECT_FALSE(f->valid);
      EXPECT_FALSE(f->lat_deg);  // empty fields, not zeros
    }
  }
  EXPECT_EQ(h.session->state(), DeviceState::streaming);  // sentences still arrive
  gps->set_fix(true);
  ASSERT_TRUE(h.wait(
      [&] {
        return std::get_if<protocol::GnssFix>(&h.records.back()) != nullptr &&
               std::get<protocol::GnssFix>(h.records.back()).valid;
      },
      5s));
  const auto status = h.session->status();
  EXPECT_GT(status.bad_frames, 0u);  // the corrupted sentences
  EXPECT_GT(gps->generator().corrupted(), 0u);
  EXPECT_LE(status.bad_frames, gps->generator().corrupted());
  for (const auto& f : h.all<protocol::GnssFix>()) EXPECT_EQ(f.talker, "GP");
}

TEST_F(GpsPty, UnplugGoesAbsentAndReplugComesBackAtTheHuntedRate) {
  sim::GpsReceiverOptions o;
  o.baud = 38400;
  o.period = 500ms;
  make_gps(o);
  h.start("gps", section({{"baud", 4800}}), "nmea-gps");
  ASSERT_TRUE(h.wait([&] { return valid_fixes().size() >= 3; }, 20s));
  gps->endpoint().hangup();
  ASSERT_TRUE(h.wait_state(DeviceState::absent, 3s));
  const std::size_t before = valid_fixes().size();
  const auto changes = h.counter("baud_changes");
  ASSERT_FALSE(gps->endpoint().reappear());
  ASSERT_TRUE(h.wait([&] { return valid_fixes().size() >= before + 3; }, 8s));
  EXPECT_EQ(h.session->status().reconnects, 1u);
  EXPECT_EQ(h.counter("baud_changes"), changes);  // reopened at 38400, no new hunt
}

TEST_F(GpsPty, FixedWrongBaudNeverStreams) {
  sim::GpsReceiverOptions o;
  o.baud = 9600;
  o.period = 200ms;
  make_gps(o);
  h.start("gps", section({{"baud", 4800}, {"hunt_baud", false}}), "nmea-gps");
  test::run_for(h.io, 2500ms);
  EXPECT_TRUE(valid_fixes().empty());
  EXPECT_NE(h.session->state(), DeviceState::streaming);
  EXPECT_GT(h.session->status().skipped_bytes, 0u);
  EXPECT_EQ(h.counter("baud_changes"), 0u);
}

namespace {

struct TetherPty : testing::Test {
  test::TempDir dir;
  test::DeviceHarness h;
  std::unique_ptr<sim::SimSmartTether> tether;

  void make_tether(sim::SmartTetherOptions o) {
    o.link = dir / "tether";
    o.period = 200ms;
    auto t = sim::SimSmartTether::create(h.io, o, test::anchored_boat(kLat, kLon, 30.0),
                                         test::circling_rov(40.0, 10.0, 20.0, 120.0));
    ASSERT_TRUE(t) << t.error().message();
    tether = std::move(*t);
    tether->start();
  }
  json section(const std::string& mode) {
    return {{"path", (dir / "tether").string()}, {"mode", mode}, {"hunt_window_ms", 500}};
  }
};

}  // namespace

TEST_F(TetherPty, RelativeModeGivesOffsetsWithinTheirError) {
  sim::SmartTetherOptions o;
  o.mode = sim::SmartTetherOptions::Mode::relative;
  o.frame = 'T';
  make_tether(o);
  h.start("tether", section("relative"), "kcf-tether");
  ASSERT_TRUE(h.wait([&] { return h.count<protocol::TetherOffset>() >= 15; }, 10s));
  EXPECT_EQ(h.session->state(), DeviceState::streaming);
  for (const auto& off : h.all<protocol::TetherOffset>()) {
    EXPECT_TRUE(off.valid);
    EXPECT_EQ(off.frame, 'T');
    // ~40 m out: sigma = 0.3 + 0.02 * range, well under 5 sigma of 2 m.
    EXPECT_NEAR(off.dn_m, 50.0, 10.0 + 5 * 2.0);
    EXPECT_NEAR(off.de_m, 0.0, 10.0 + 5 * 2.0);
    EXPECT_GE(off.dd_m, -5 * 2.0);
  }
  EXPECT_EQ(h.counter("other_mode_records"), 0u);
}

TEST_F(TetherPty, MagneticFrameRotatesByTheDeclination) {
  // A fixed ROV 30 m true north; declination 10 E: magnetic north is 10 degrees east of true,
  // so the ROV is at a magnetic bearing of -10 degrees.
  sim::SmartTetherOptions o;
  o.mode = sim::SmartTetherOptions::Mode::relative;
  o.frame = 'M';
  o.declination_deg = 10.0;
  o.base_error_m = 0.0;
  o.error_per_metre = 0.0;
  sim::TetherSentenceGenerator g(o, test::anchored_boat(kLat, kLon, 0.0), [](double) {
    return sim::RovOffset{30.0, 0.0, 5.0};
  });
  const std::string s = g.sentence(0.0);
  protocol::nmea::NmeaDecoder d;
  struct Out final : protocol::RecordSink {
    std::vector<protocol::Record> r;
    void on_record(protocol::Record&& x) override { r.push_back(std::move(x)); }
  } out;
  ASSERT_TRUE(d.decode(protocol::Frame{protocol::as_bytes(s), {}}, out)) << s;
  const auto& off = std::get<protocol::TetherOffset>(out.r.at(0));
  EXPECT_EQ(off.frame, 'M');
  EXPECT_NEAR(std::atan2(off.de_m, off.dn_m) * 180.0 / std::acos(-1.0), -10.0, 0.1);
  EXPECT_NEAR(std::hypot(off.dn_m, off.de_m), 30.0, 0.01);
}

TEST_F(TetherPty, AbsoluteModeGivesTheRovsGga) {
  sim::SmartTetherOptions o;
  o.mode = sim::SmartTetherOptions::Mode::absolute;
  make_tether(o);
  h.start("tether", section("absolute"), "kcf-tether");
  ASSERT_TRUE(h.wait([&] { return h.count<protocol::GnssFix>() >= 15; }, 10s));
  EXPECT_EQ(h.session->state(), DeviceState::streaming);
  for (const auto& f : h.all<protocol::GnssFix>()) {
    EXPECT_EQ(f.sentence, "GGA");
    EXPECT_EQ(f.talker, "GP");
    EXPECT_EQ(f.quality, 6);  // estimated: a tether-derived fix
    // About 40-60 m north of the boat.
    const double north_m = (*f.lat_deg - kLat) * kMetresPerDegree;
    EXPECT_GT(north_m, 20.0);
    EXPECT_LT(north_m, 70.0);
  }
}

TEST_F(TetherPty, SentencesOfTheOtherModeAreCounted) {
  sim::SmartTetherOptions o;
  o.mode = sim::SmartTetherOptions::Mode::absolute;
  make_tether(o);
  h.start("tether", section("relative"), "kcf-tether");
  ASSERT_TRUE(h.wait([&] { return h.counter("other_mode_records") >= 5; }, 10s));
  EXPECT_NE(h.session->state(), DeviceState::streaming);  // still waiting for $PKCFR
  EXPECT_GE(h.count<protocol::GnssFix>(), 5u);            // published all the same
}
