// cavemapd's NMEA output in-process (docs/georeferencing.md): its config and the rule that an
// output is never a device, the TCP side on port 0 read by a client and the project's decoder,
// nothing sent while the position is unknown, a slow client dropped, the pty and the serial
// port written, and a pty nobody reads flushed rather than filled with stale positions.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/nmea_output.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace ip = boost::asio::ip;

namespace {

std::string config_error(const nlohmann::json& j) {
  auto c = daemon::parse_config(j.dump());
  return c ? std::string() : c.error();
}

struct Collected final : protocol::StreamSink {
  std::vector<protocol::GnssFix> fixes;
  std::vector<protocol::GnssHeading> headings;
  std::uint64_t errors = 0;
  void on_record(protocol::Record&& r) override {
    if (auto* f = std::get_if<protocol::GnssFix>(&r)) fixes.push_back(*f);
    if (auto* h = std::get_if<protocol::GnssHeading>(&r)) headings.push_back(*h);
  }
  void on_decode_error(const protocol::Frame&, const protocol::DecodeError&) override { ++errors; }
};

Collected decode_all(const std::string& bytes, protocol::StreamStats* stats = nullptr) {
  protocol::StreamDecoder d(protocol::nmea::make_framer(), protocol::nmea::make_decoder());
  Collected c;
  d.feed(protocol::as_bytes(bytes), {1, 2}, c);
  if (stats != nullptr) *stats = d.stats();
  return c;
}

std::int64_t steady_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Harness {
  explicit Harness(daemon::DaemonConfig c)
      : config(std::move(c)),
        api(io, config.api, {{"class", "VERSION"}}),
        watch(api),
        context{io, config, bus, raw_sink, api, watch, [](std::string_view) {}},
        nmea(context, [this] { return position; }) {}
  boost::asio::io_context io;
  daemon::DaemonConfig config;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  daemon::ApiServer api;
  daemon::WatchHub watch;
  daemon::AppContext context;
  std::optional<daemon::EstimatedPosition> position;
  daemon::NmeaOutput nmea;
};

daemon::DaemonConfig config_with(const nlohmann::json& nmea) {
  auto c = daemon::parse_config(nlohmann::json{{"nmea", nmea}}.dump());
  EXPECT_TRUE(c) << c.error();
  return c ? std::move(*c) : daemon::DaemonConfig{};
}

daemon::EstimatedPosition a_position() {
  daemon::EstimatedPosition p;
  p.steady_ns = steady_now();
  p.lat_deg = 36.0455205751;
  p.lon_deg = 14.1945205751;
  p.height_msl_m = -12.346;
  p.geoid_sep_m = 38.4;
  p.heading_deg = 271.5;
  p.sigma_horizontal_m = 0.8;
  p.sigma_vertical_m = 0.1;
  p.sources = 3;
  return p;
}

// A TCP reader of the stream on the harness's loop.
struct StreamClient {
  explicit StreamClient(boost::asio::io_context& io) : socket(io) {}
  bool connect(std::uint16_t port) {
    boost::system::error_code ec;
    socket.connect({ip::make_address("127.0.0.1"), port}, ec);
    if (ec) return false;
    read_more();
    return true;
  }
  void read_more() {
    socket.async_read_some(boost::asio::buffer(buffer),
                           [this](boost::system::error_code ec, std::size_t n) {
                             if (ec) {
                               closed = true;
                               return;
                             }
                             received.append(buffer.data(), n);
                             read_more();
                           });
  }
  ip::tcp::socket socket;
  std::array<char, 4096> buffer{};
  std::string received;
  bool closed = false;
};

}  // namespace

TEST(NmeaOutputConfig, DefaultsAreLoopbackPort10110AtOneHertz) {
  auto c = daemon::parse_config("{}");
  ASSERT_TRUE(c) << c.error();
  EXPECT_TRUE(c->nmea.enabled);
  EXPECT_EQ(c->nmea.bind, "127.0.0.1");
  EXPECT_EQ(c->nmea.port, 10110u);
  EXPECT_DOUBLE_EQ(c->nmea.rate_hz, 1.0);
  EXPECT_EQ(c->nmea.sentences.talker, "IN");
  EXPECT_TRUE(c->nmea.sentences.gga && c->nmea.sentences.rmc && c->nmea.sentences.hdt &&
              c->nmea.sentences.gst);
  EXPECT_TRUE(c->nmea.serial_path.empty());
  EXPECT_EQ(c->nmea.serial_baud, 4800u);
}

TEST(NmeaOutputConfig, BeyondLoopbackTheReadersMustBeListed) {
  EXPECT_NE(config_error({{"nmea", {{"bind", "0.0.0.0"}}}}).find("nmea.allow_from: required"),
            std::string::npos);
  auto c = daemon::parse_config(
      R"({"nmea":{"bind":"0.0.0.0","allow_from":["192.168.1.0/24","10.0.0.7","fd00::/8"]}})");
  ASSERT_TRUE(c) << c.error();
  const auto& n = c->nmea;
  EXPECT_TRUE(daemon::address_allowed(n, ip::make_address("192.168.1.44")));
  EXPECT_TRUE(daemon::address_allowed(n, ip::make_address("10.0.0.7")));
  EXPECT_TRUE(daemon::address_allowed(n, ip::make_address("::ffff:192.168.1.9")));
  EXPECT_TRUE(daemon::address_allowed(n, ip::make_address("fd12::1")));
  EXPECT_TRUE(daemon::address_allowed(n, ip::make_address("127.0.0.1")));
  EXPECT_FALSE(daemon::address_allowed(n, ip::make_address("192.168.2.1")));
  EXPECT_FALSE(daemon::address_allowed(n, ip::make_address("10.0.0.8")));
  EXPECT_FALSE(daemon::address_allowed(n, ip::make_address("2001:db8::1")));
  EXPECT_NE(config_error({{"nmea", {{"allow_from", {"192.168.1.0/33"}}}}})
                .find("\"192.168.1.0/33\" is not an address or a network"),
            std::string::npos);
  EXPECT_NE(config_error({{"nmea", {{"allow_from", "10.0.0.0/8"}}}}).find("must be a list"),
            std::string::npos);
}

TEST(NmeaOutputConfig, BadValuesNameTheirKey) {
  EXPECT_NE(config_error({{"nmea", {{"talker", "gps"}}}}).find("nmea.talker"), std::string::npos);
  EXPECT_NE(config_error({{"nmea", {{"sentences", {"GGA", "VTG"}}}}})
                .find("nmea.sentences: VTG is not one of GGA, RMC, HDT, GST"),
            std::string::npos);
  EXPECT_NE(config_error({{"nmea", {{"sentences", nlohmann::json::array()}}}}).find("non-empty"),
            std::string::npos);
  EXPECT_NE(config_error({{"nmea", {{"rate_hz", 50}}}}).find("nmea.rate_hz"), std::string::npos);
  EXPECT_NE(config_error({{"nmea", {{"serial", {{"path", "/dev/ttyUSB7"}, {"baud", 4801}}}}}})
                .find("nmea.serial.baud: 4801 is not a supported baud rate"),
            std::string::npos);
  EXPECT_NE(config_error({{"nmea", {{"colour", "red"}}}}).find("nmea.colour"), std::string::npos);
}

// The safety rule: the plotter's port is an output, never one of the ROV's devices.
TEST(NmeaOutputConfig, AnOutputIsNeverADevicePathEvenThroughASymlinkOrWhenDisabled) {
  test::TempDir dir;
  std::ofstream(dir / "ttyROV") << "";
  std::filesystem::create_symlink(dir / "ttyROV", dir / "rov-by-id");
  const std::string rov = (dir / "ttyROV").string();
  EXPECT_NE(config_error(
                {{"devices", {{"rov", {{"path", rov}}}}}, {"nmea", {{"serial", {{"path", rov}}}}}})
                .find("nmea.serial.path: " + rov + " is the line of devices.rov"),
            std::string::npos);
  EXPECT_NE(config_error({{"devices", {{"rov", {{"path", rov}}}}},
                          {"nmea", {{"serial", {{"path", (dir / "rov-by-id").string()}}}}}})
                .find("is the line of devices.rov"),
            std::string::npos);
  EXPECT_NE(config_error({{"devices", {{"tether", {{"path", rov}, {"enabled", false}}}}},
                          {"nmea", {{"pty_link", rov}}}})
                .find("nmea.pty_link: " + rov + " is the line of devices.tether"),
            std::string::npos);
  EXPECT_EQ(config_error({{"devices", {{"rov", {{"path", rov}}}}},
                          {"nmea", {{"serial", {{"path", (dir / "ttyPLOTTER").string()}}}}}}),
            "");
}

TEST(NmeaOutput, ServesGgaRmcHdtGstOnPortZeroAndNothingWhileUnknown) {
  Harness h(config_with({{"port", 0}}));
  h.nmea.start();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.port() != 0; }, 5s));
  StreamClient client(h.io);
  ASSERT_TRUE(client.connect(h.nmea.port()));
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.status()->at("clients") == 1; }, 5s));

  h.nmea.emit();  // unknown: nothing
  test::run_for(h.io, 100ms);
  EXPECT_TRUE(client.received.empty()) << client.received;
  EXPECT_EQ(h.nmea.status()->at("unknown"), 1);

  h.position = a_position();
  h.nmea.emit();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return client.received.size() > 150; }, 5s));
  protocol::StreamStats stats;
  const Collected c = decode_all(client.received, &stats);
  EXPECT_EQ(stats.framer.frames, 4u);
  EXPECT_EQ(stats.framer.bad_frames, 0u);
  ASSERT_EQ(c.fixes.size(), 2u);
  EXPECT_EQ(c.fixes[0].talker, "IN");
  EXPECT_EQ(c.fixes[0].quality, 6);
  EXPECT_EQ(c.fixes[0].satellites, 3);
  EXPECT_NEAR(*c.fixes[0].lat_deg, 36.0455205751, 2e-8);
  EXPECT_NEAR(*c.fixes[0].lon_deg, 14.1945205751, 2e-8);
  EXPECT_NEAR(*c.fixes[0].alt_msl_m, -12.346, 0.006);
  // HDOP: sigma over the GPS model's sigma per HDOP unit (pose.boat.gps_sigma_m, 2.5 m).
  EXPECT_NEAR(*c.fixes[0].hdop, 0.8 / 2.5, 0.006);
  EXPECT_EQ(c.fixes[1].mode, 'E');
  ASSERT_EQ(c.headings.size(), 1u);
  EXPECT_DOUBLE_EQ(c.headings[0].true_deg, 271.5);
  // The time is the state's, on the UTC clock: today.
  ASSERT_TRUE(c.fixes[1].date);
  const auto s = h.nmea.status();
  EXPECT_EQ(s->at("rounds"), 1);
  EXPECT_EQ(s->at("sentences"), 4);

  // What a client sends is read and ignored; the stream goes on.
  boost::asio::write(client.socket, boost::asio::buffer(std::string("$PMTK220,100*2F\r\n")));
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.status()->at("bytes_ignored") == 17; }, 5s));
  const std::size_t before = client.received.size();
  h.nmea.emit();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return client.received.size() > before; }, 5s));
  h.nmea.stop();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return client.closed; }, 5s));
}

TEST(NmeaOutput, TheTimerSendsAtTheConfiguredRate) {
  Harness h(config_with({{"port", 0}, {"rate_hz", 10}}));
  h.position = a_position();
  h.nmea.start();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.port() != 0; }, 5s));
  StreamClient client(h.io);
  ASSERT_TRUE(client.connect(h.nmea.port()));
  // Rounds counted by the component: at 10 Hz, 5 of them take half a second of loop time;
  // the assertion is on the count reached, not on how long it took.
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.status()->at("rounds") >= 5; }, 10s));
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return decode_all(client.received).fixes.size() >= 6; }, 5s));
  h.nmea.stop();
}

TEST(NmeaOutput, AClientThatStopsReadingIsDroppedAndTheOthersGoOn) {
  Harness h(config_with({{"port", 0}, {"max_queue_bytes", 64 * 1024}}));
  h.position = a_position();
  h.nmea.start();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.port() != 0; }, 5s));
  // A client that never reads: a blocking socket of our own, with a tiny receive buffer.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  int small = 1024;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(h.nmea.port());
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  StreamClient reader(h.io);
  ASSERT_TRUE(reader.connect(h.nmea.port()));
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.nmea.status()->at("clients") == 2; }, 5s));
  // The kernel's buffers (a small send buffer, the reader's smaller receive buffer) take the
  // first tens of kilobytes; then the queue grows to its bound. Bursts of 100 rounds (30 kB)
  // stay below the bound for the client that reads between them.
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        for (int i = 0; i < 100; ++i) h.nmea.emit();
        return h.nmea.status()->at("dropped_slow") == 1;
      },
      20s))
      << h.nmea.status()->dump() << " received " << reader.received.size();
  EXPECT_EQ(h.nmea.status()->at("clients"), 1);
  const std::size_t before = reader.received.size();
  h.nmea.emit();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return reader.received.size() > before; }, 5s));
  ::close(fd);
  h.nmea.stop();
}

TEST(NmeaOutput, APtyForALocalProgramIsFlushedWhileNobodyReadsIt) {
  test::TempDir dir;
  const auto link = dir / "nmea";
  Harness h(config_with({{"port", 0}, {"pty_link", link.string()}}));
  h.position = a_position();
  h.nmea.start();
  ASSERT_TRUE(std::filesystem::is_symlink(link));
  // Nobody has it open: three rounds are thrown away, not queued for the first reader.
  h.nmea.emit();
  h.nmea.emit();
  h.nmea.emit();
  EXPECT_EQ(h.nmea.status()->at("pty").at("writes_no_reader"), 3);
  const int fd = ::open(link.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  h.nmea.emit();
  std::string got;
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        char buf[1024];
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n > 0) got.append(buf, static_cast<std::size_t>(n));
        return decode_all(got).fixes.size() >= 2;
      },
      5s));
  const Collected c = decode_all(got);
  EXPECT_EQ(c.fixes.size(), 2u) << "only the round sent while it was open";
  EXPECT_EQ(c.errors, 0u);
  ::close(fd);
  h.nmea.stop();
  EXPECT_FALSE(std::filesystem::exists(link)) << "the daemon removes its own link";
}

TEST(NmeaOutput, ASerialPortToAPlotterIsWrittenAtItsBaud) {
  test::TempDir dir;
  boost::asio::io_context plotter_io;
  // The plotter's end of the cable: a pty the output opens as its serial port.
  auto plotter = sim::PtyEndpoint::create(plotter_io, {dir / "plotter", 4800, 1 << 16});
  ASSERT_TRUE(plotter) << plotter.error().message();
  std::string got;
  (*plotter)->on_receive([&](protocol::Bytes b, protocol::RxTime) {
    got.append(reinterpret_cast<const char*>(b.data()), b.size());
  });
  Harness h(config_with(
      {{"port", 0}, {"serial", {{"path", (dir / "plotter").string()}, {"baud", 4800}}}}));
  h.position = a_position();
  h.nmea.start();
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        plotter_io.poll();
        return h.nmea.status()->at("serial").at("state") == "open";
      },
      5s))
      << h.nmea.status()->dump();
  h.nmea.emit();
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        plotter_io.poll();
        return decode_all(got).fixes.size() >= 2;
      },
      5s));
  EXPECT_EQ(decode_all(got).errors, 0u);
  EXPECT_GT(h.nmea.status()->at("serial").at("bytes_out").get<int>(), 150);
  h.nmea.stop();
}

TEST(NmeaOutput, APtyLinkNeverReplacesAFileThatIsNotASymlink) {
  test::TempDir dir;
  const auto path = dir / "precious";
  std::ofstream(path) << "not ours";
  Harness h(config_with({{"port", 0}, {"pty_link", path.string()}}));
  h.nmea.start();
  EXPECT_EQ(h.nmea.status()->at("pty").at("state"), "refused");
  EXPECT_EQ(test::read_file(path), "not ours");
  h.nmea.stop();
}
