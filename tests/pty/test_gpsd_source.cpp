// The gpsd driver against a real gpsd (Debian's), fed by its own gpsfake with a log the
// simulated receiver wrote, on a port of the test's own: TPV into fixes, ATT into headings,
// only ?WATCH ever sent, and a gpsd restart survived (the session reconnects, WATCH again).

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "api_test_client.hpp"
#include "cavemap/protocol/nmea/encoder.hpp"
#include "cavemap/protocol/nmea/gpsd_json.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/gps_receiver.hpp"
#include "device_harness.hpp"
#include "trajectories.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using protocol::DeviceState;

namespace {

constexpr const char* kGpsfake = "/usr/bin/gpsfake";
constexpr const char* kGpsd = "/usr/sbin/gpsd";
constexpr double kLat = 20.5;
constexpr double kLon = -87.2;

// Today's UTC date: gpsd "corrects" dates it finds implausible (its WKRO check), so the log
// must not be from years ago. Read once, when the log is written: the fixes carry the log's
// date, whatever the clock says by the time they are checked (a run across midnight UTC).
protocol::UtcDate today() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  return {tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday};
}

struct GpsdSource : testing::Test {
  test::TempDir dir;
  test::DeviceHarness h;
  unsigned port = 0;
  protocol::UtcDate log_date;  // the date in the log's RMC sentences
  std::optional<sim::ChildProcess> gpsfake;

  void SetUp() override {
    CAVEMAP_REQUIRE_SETUP(std::filesystem::exists(kGpsfake) && std::filesystem::exists(kGpsd),
                          "gpsd or gpsfake is not installed (Debian packages gpsd, gpsd-clients; "
                          "./setup.sh test installs them)");
    write_log();
  }
  void TearDown() override { stop_gpsfake(); }

  // Thirty 1 Hz epochs of the simulated u-blox, each with a dual-antenna HDT.
  void write_log() {
    sim::GpsReceiverOptions o;
    o.model = sim::GpsModel::sirf;
    o.magvar_deg = 20.5;
    log_date = today();
    o.start_date = log_date;
    o.start_tod_ms = 0;  // 00:00:00 so that 30 s never crosses midnight
    sim::GpsSentenceGenerator g(o, test::anchored_boat(kLat, kLon, 30.0));
    std::ofstream out(dir / "sim.log", std::ios::binary);
    out << "# Simulated SiRF receiver (cavemap tools/sim), for gpsfake\n";
    for (int t = 0; t < 30; ++t) {
      for (const auto& s : g.epoch(t)) out << s;
      out << protocol::nmea::encode_hdt(protocol::GnssHeading{{}, "GP", 274.07});
    }
  }
  // The first start picks the port; a restart (gpsd comes back) keeps it, as the driver's
  // configuration names it.
  void start_gpsfake() {
    const bool pick_port = port == 0;
    for (int attempt = 0; attempt < 5; ++attempt) {
      if (pick_port) port = test::recently_free_tcp_port();
      // -n: gpsd reads the pty at once; -c: a sentence every 50 ms; the log loops.
      const char* path = std::getenv("PATH");
      auto c = sim::ChildProcess::spawn(
          {kGpsfake, "-q", "-n", "-c", "0.05", "-P", std::to_string(port),
           (dir / "sim.log").string()},
          {std::string("PATH=") + (path ? path : "/usr/bin:/bin") + ":/usr/sbin:/sbin"},
          dir / "gpsfake.out");
      ASSERT_TRUE(c) << c.error();
      gpsfake.emplace(std::move(*c));
      if (gpsd_answers(20s)) return;
      stop_gpsfake();
      if (!pick_port) break;
    }
    FAIL() << "gpsd did not answer on port " << port << "; gpsfake output:\n"
           << test::read_file(dir / "gpsfake.out");
  }
  // Our gpsd listens on `port`: it greets a client with its VERSION. False if gpsfake exits
  // first (its gpsd could not bind the port) or the deadline passes.
  bool gpsd_answers(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline && gpsfake->running()) {
      if (auto c = test::ApiTestClient::connect(port, 200ms)) {
        const auto greeting = c->read_json(2s);
        return greeting && greeting->value("class", "") == "VERSION";
      }
    }
    return false;
  }
  void stop_gpsfake() {
    if (!gpsfake) return;
    // SIGINT: gpsfake's cleanup stops its gpsd too (SIGKILL would orphan it).
    gpsfake->signal(SIGINT);
    if (!gpsfake->wait_for(10s)) gpsfake->signal(SIGKILL);
    gpsfake.reset();
  }
  std::vector<protocol::GnssFix> valid_fixes() const {
    std::vector<protocol::GnssFix> out;
    for (const auto& f : h.all<protocol::GnssFix>()) {
      if (f.valid) out.push_back(f);
    }
    return out;
  }
  std::string diagnostics() const {
    return "state " + std::string(protocol::to_string(h.session->state())) + ": " +
           h.session->status().message + "\ngpsfake output:\n" +
           test::read_file(dir / "gpsfake.out");
  }
};

}  // namespace

TEST_F(GpsdSource, TpvAndAttFromARealGpsdAndARestart) {
  start_gpsfake();
  h.start("gps",
          {{"driver", "gpsd"},
           {"link", "tcp"},
           {"host", "127.0.0.1"},
           {"port", port},
           {"reopen_max_ms", 500}},
          "nmea-gps");
  ASSERT_TRUE(h.wait([&] { return valid_fixes().size() >= 5; }, 30s)) << diagnostics();
  EXPECT_EQ(h.session->state(), DeviceState::streaming);
  const auto fixes = valid_fixes();
  bool dated = false;
  for (const auto& f : fixes) {
    EXPECT_EQ(f.sentence, "TPV");
    EXPECT_NEAR(*f.lat_deg, kLat, 10.0 / 111'320.0);
    EXPECT_NEAR(*f.lon_deg, kLon, 10.0 / 100'000.0);
    // gpsd reports the variation of its own geomagnetic model (about -2 degrees here), not
    // the RMC field; either way it reaches the GnssFix the ROV compass uses.
    ASSERT_TRUE(f.magvar_deg);
    EXPECT_LT(std::abs(*f.magvar_deg), 30.0);
    EXPECT_TRUE(f.alt_msl_m);
    // gpsd gives time only once RMC has supplied the date.
    if (f.date) {
      EXPECT_EQ(*f.date, log_date);
    }
    dated |= f.date.has_value();
  }
  EXPECT_TRUE(dated);
  ASSERT_TRUE(h.wait([&] { return h.count<protocol::GnssHeading>() >= 1; }, 10s));
  EXPECT_DOUBLE_EQ(h.all<protocol::GnssHeading>().front().true_deg, 274.07);

  const auto watch_bytes = protocol::gpsd::kWatchRequest.size();
  EXPECT_EQ(h.session->status().bytes_out, watch_bytes);
  EXPECT_EQ(h.session->status().writes_refused, 0u);

  // gpsd goes away (restart): absent, then back with a new connection and a new WATCH.
  stop_gpsfake();
  ASSERT_TRUE(h.wait_state(DeviceState::absent, 10s)) << diagnostics();
  const std::size_t before = valid_fixes().size();
  start_gpsfake();
  ASSERT_TRUE(h.wait([&] { return valid_fixes().size() >= before + 3; }, 30s)) << diagnostics();
  EXPECT_GE(h.session->status().reconnects, 1u);
  EXPECT_EQ(h.session->status().bytes_out % watch_bytes, 0u);
  EXPECT_GE(h.session->status().bytes_out, 2 * watch_bytes);
  EXPECT_EQ(h.session->status().writes_refused, 0u);
}

TEST(GpsdDriver, MaySendOnlyTheWatchRequest) {
  const nlohmann::json section = {{"driver", "gpsd"}, {"link", "tcp"}, {"port", 2947}};
  protocol::ConfigNode node(section, "devices.gps");
  const auto config = drivers::parse_device_config(node, "gps", "nmea-gps");
  const auto driver = config.make_driver();
  EXPECT_TRUE(driver->may_send(protocol::as_bytes(protocol::gpsd::kWatchRequest)));
  EXPECT_FALSE(driver->may_send(protocol::as_bytes("?WATCH={\"enable\":true,\"raw\":2};\n")));
  EXPECT_FALSE(driver->may_send(protocol::as_bytes("&/dev/ttyACM0=b562\n")));
  EXPECT_FALSE(driver->may_send({}));
}
