// cavemapd's NMEA 0183 output read by real clients (docs/georeferencing.md): the daemon runs on
// a simulated Smart Tether (absolute mode, KCF's GGA of the ROV, no error) and a simulated
// VideoRay (depth and compass), so the pose it estimates holds still. Debian's gpsd then reads
// the TCP stream (`gpsd -N tcp://127.0.0.1:PORT`) and the pty output as a serial device, and
// `gpspipe -w`'s TPV reports must match the daemon's own pose (its `pose` reply) within a
// centimetre, marked as dead reckoning; the project's own decoder reads the stream too.

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/rov/videoray_pro3_sim.hpp"
#include "cavemap/sim/smart_tether.hpp"
#include "daemon_process.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

constexpr const char* kGpsd = "/usr/sbin/gpsd";
constexpr const char* kGpspipe = "/usr/bin/gpspipe";
constexpr double kLat = 36.0455;
constexpr double kLon = 14.1945;
constexpr double kGeoidSep = 38.4;
constexpr double kDepth = 12.5;
constexpr double kMetresPerDegree = 111'320.0;  // of latitude; longitude × cos(lat)

// Horizontal distance between two WGS84 positions a few metres apart.
double metres_between(double lat1, double lon1, double lat2, double lon2) {
  const double dn = (lat2 - lat1) * kMetresPerDegree;
  const double de = (lon2 - lon1) * kMetresPerDegree * std::cos(lat1 * M_PI / 180.0);
  return std::hypot(dn, de);
}

// Reads what arrives on 127.0.0.1:port for `duration`.
std::string read_tcp(unsigned port, std::chrono::milliseconds duration) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string got;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    const auto end = std::chrono::steady_clock::now() + duration;
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  return got;
}

struct Fixes final : protocol::StreamSink {
  std::vector<protocol::GnssFix> fixes;
  std::vector<protocol::GnssHeading> headings;
  void on_record(protocol::Record&& r) override {
    if (auto* f = std::get_if<protocol::GnssFix>(&r)) fixes.push_back(*f);
    if (auto* h = std::get_if<protocol::GnssHeading>(&r)) headings.push_back(*h);
  }
};

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object()) out.push_back(std::move(j));
  }
  return out;
}

class NmeaE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kGpsd) || !std::filesystem::exists(kGpspipe)) {
      if (std::getenv("CI") != nullptr) FAIL() << "gpsd and gpspipe are test packages in CI";
      GTEST_SKIP() << "gpsd or gpspipe is not installed (Debian packages gpsd, gpsd-clients)";
    }
    // The ROV 8 m north and 6 m east of a boat at anchor, 12.5 m down, heading 80 degrees;
    // no tether error and no sensor noise, so the estimate holds still.
    sim::SmartTetherOptions t;
    t.mode = sim::SmartTetherOptions::Mode::absolute;
    t.link = d.dir() / "tether";
    t.base_error_m = 0.0;
    t.error_per_metre = 0.0;
    const sim::BoatTrajectory boat = [](double) {
      sim::BoatState b;
      b.lat_deg = kLat;
      b.lon_deg = kLon;
      b.geoid_sep_m = kGeoidSep;
      return b;
    };
    const sim::RovTrajectory rov = [](double) { return sim::RovOffset{8.0, 6.0, kDepth}; };
    auto tether = sim::SimSmartTether::create(io, t, boat, rov);
    ASSERT_TRUE(tether) << tether.error().message();
    tether_ = std::move(*tether);
    tether_->start();
    sim::rov::VideoRayPro3Sim::Options r;
    r.pty = {d.dir() / "rov", 9600, 1 << 16};
    sim::rov::RovTruth still;
    still.depth_m = kDepth;
    still.heading_deg = 80.0;
    auto rov_sim = sim::rov::VideoRayPro3Sim::create(io, r, sim::rov::constant(still));
    ASSERT_TRUE(rov_sim) << rov_sim.error().message();
    rov_ = std::move(*rov_sim);
    rov_->start();
    const nlohmann::json config = {
        {"devices",
         {{"tether", {{"path", (d.dir() / "tether").string()}, {"mode", "absolute"}}},
          {"rov", {{"path", (d.dir() / "rov").string()}}}}},
        {"pose",
         {{"anchor", {{"lat_deg", kLat}, {"lon_deg", kLon}, {"height_m", kGeoidSep}}},
          {"declination_deg", 0.0}}},
        {"map", {{"enabled", false}}},
        {"nmea", {{"port", 0}, {"rate_hz", 5}, {"pty_link", (d.dir() / "nmea-pty").string()}}}};
    ASSERT_TRUE(d.start(config)) << d.error();
    std::optional<test::ApiTestClient> c;
    ASSERT_TRUE(test::run_until(
        io,
        [&] {
          if (!c) {
            auto k = test::ApiTestClient::connect(d.port(), 100ms);
            if (k && k->read_json()) c.emplace(std::move(*k));
            return false;
          }
          auto pose = c->request({{"cmd", "pose"}}, "POSE");
          auto status = c->request({{"cmd", "status"}}, "STATUS");
          if (!pose || !status) return false;
          pose_ = (*pose)["state"];
          if (status->contains("nmea") && (*status)["nmea"]["port"].is_number()) {
            nmea_port_ = (*status)["nmea"]["port"].get<unsigned>();
          }
          return pose_.value("known", false) && nmea_port_ != 0;
        },
        20s))
        << pose_.dump() << "\n"
        << d.output();
    client_.emplace(std::move(*c));
  }
  void TearDown() override {
    if (gpsd_) {
      gpsd_->signal(SIGTERM);
      if (!gpsd_->wait_for(5s)) gpsd_->signal(SIGKILL);
    }
    if (client_) {
      EXPECT_EQ(d.stop(), 0) << d.output();
    }
  }
  // The daemon's pose now (the simulators keep running while the test waits).
  nlohmann::json pose_now() {
    test::run_for(io, 50ms);
    auto p = client_->request({{"cmd", "pose"}}, "POSE");
    return p ? (*p)["state"] : nlohmann::json();
  }

  test::DaemonProcess d;
  boost::asio::io_context io;
  std::unique_ptr<sim::SimSmartTether> tether_;
  std::unique_ptr<sim::rov::VideoRayPro3Sim> rov_;
  std::optional<test::ApiTestClient> client_;
  std::optional<sim::ChildProcess> gpsd_;
  nlohmann::json pose_;
  unsigned nmea_port_ = 0;
};

}  // namespace

TEST_F(NmeaE2e, TheProjectsDecoderReadsTheDaemonsPoseBack) {
  // The simulators must keep sending while we read: read in slices, turning their loop.
  std::string stream;
  for (int i = 0; i < 6; ++i) {
    test::run_for(io, 100ms);
    stream += read_tcp(nmea_port_, 400ms);
  }
  protocol::StreamDecoder decoder(protocol::nmea::make_framer(), protocol::nmea::make_decoder());
  Fixes got;
  decoder.feed(protocol::as_bytes(stream), {1, 2}, got);
  EXPECT_EQ(decoder.stats().framer.bad_frames, 0u);
  EXPECT_EQ(decoder.stats().decode_errors, 0u);
  ASSERT_GE(got.fixes.size(), 4u) << stream << "\n" << d.output();
  const nlohmann::json pose = pose_now();
  for (const auto& f : got.fixes) {
    EXPECT_EQ(f.talker, "IN");
    ASSERT_TRUE(f.lat_deg && f.lon_deg);
    EXPECT_LT(metres_between(*f.lat_deg, *f.lon_deg, pose["lat_deg"].get<double>(),
                             pose["lon_deg"].get<double>()),
              0.01)
        << f.sentence;
    if (f.sentence == "GGA") {
      EXPECT_EQ(f.quality, 6);     // estimated
      EXPECT_EQ(f.satellites, 3);  // tether, depth gauge, compass
      EXPECT_NEAR(*f.alt_msl_m, pose["z"].get<double>(), 0.01);
      EXPECT_NEAR(*f.geoid_sep_m, kGeoidSep, 0.005);
    }
  }
  ASSERT_FALSE(got.headings.empty());
  EXPECT_NEAR(got.headings.front().true_deg, pose["heading_deg"].get<double>(), 0.006);
  // About 8 m north and 6 m east of the boat, 12.5 m down.
  EXPECT_NEAR(pose["y"].get<double>(), 8.0, 0.05);
  EXPECT_NEAR(pose["x"].get<double>(), 6.0, 0.05);
  EXPECT_NEAR(pose["depth_m"].get<double>(), kDepth, 0.05);
}

TEST_F(NmeaE2e, GpsdReadsTheTcpStreamAndThePtyAndItsTpvMatchesThePose) {
  const unsigned gpsd_port = test::recently_free_tcp_port();
  const auto pty = d.dir() / "nmea-pty";
  ASSERT_TRUE(std::filesystem::exists(pty));
  // -N foreground, -n poll at once, -b never write to a device (the pty is ours), -S its port.
  auto g = sim::ChildProcess::spawn({kGpsd, "-N", "-n", "-b", "-S", std::to_string(gpsd_port),
                                     "tcp://127.0.0.1:" + std::to_string(nmea_port_), pty.string()},
                                    {}, d.dir() / "gpsd.out");
  ASSERT_TRUE(g) << g.error();
  gpsd_.emplace(std::move(*g));

  std::string tpv_text;
  std::vector<nlohmann::json> tpvs;
  std::set<std::string> devices;
  ASSERT_TRUE(test::run_until(
      io,
      [&] {
        // gpspipe -w: gpsd's JSON; 20 lines, a few seconds at 5 Hz.
        auto pipe = sim::ChildProcess::spawn(
            {kGpspipe, "-w", "-n", "20", "127.0.0.1:" + std::to_string(gpsd_port)}, {},
            d.dir() / "gpspipe.out");
        if (!pipe) return false;
        while (!pipe->wait_for(100ms)) test::run_for(io, 10ms);
        tpv_text = test::read_file(d.dir() / "gpspipe.out");
        for (auto& j : json_lines(tpv_text)) {
          if (j.value("class", "") == "TPV" && j.contains("lat") && j.contains("lon")) {
            devices.insert(j.value("device", ""));
            tpvs.push_back(std::move(j));
          }
        }
        return devices.size() == 2 && tpvs.size() >= 4;
      },
      30s))
      << tpv_text << "\ngpsd:\n"
      << test::read_file(d.dir() / "gpsd.out");
  EXPECT_TRUE(devices.count("tcp://127.0.0.1:" + std::to_string(nmea_port_)) == 1);
  EXPECT_TRUE(devices.count(pty.string()) == 1);
  const nlohmann::json pose = pose_now();
  for (const auto& t : tpvs) {
    EXPECT_LT(metres_between(t["lat"].get<double>(), t["lon"].get<double>(),
                             pose["lat_deg"].get<double>(), pose["lon_deg"].get<double>()),
              0.01)
        << t.dump() << "\npose " << pose.dump();
    EXPECT_NEAR(t["altMSL"].get<double>(), pose["z"].get<double>(), 0.01) << t.dump();
    // A fix (2-D until gpsd has seen the GGA's altitude on that device, then 3-D).
    EXPECT_GE(t["mode"].get<int>(), 2) << t.dump();
    // gpsd's STATUS_DR: the fix is dead reckoning, as GGA quality 6 and RMC mode E say.
    EXPECT_EQ(t["status"], 5) << t.dump();
  }
}
