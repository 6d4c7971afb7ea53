// cavemapd as a black box against a hostile local user: requests whose work has no bound, a
// shutdown during them, connections that hold every slot, broken configuration files, two
// devices on one port and two daemons on one set of devices. What each guarantees is in
// docs/api.md, docs/config.md and docs/install.md.

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>

#include <fstream>
#include <functional>
#include <thread>

#include "api_test_client.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "daemon_process.hpp"
#include "mcap_check.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// A saved map whose known cells span 560 m × 560 m of one z layer at the default 0.1 m cells:
// a slice of it reads 31 million cells, about as much as one request may.
void write_wide_map(const fs::path& file) {
  mapping::OctreeMap m;
  m.set({-2800, -2800, 0}, 200);
  m.set({2800, 2800, 0}, 200);
  m.set({0, 0, 0}, 20);
  fs::create_directories(file.parent_path());
  ASSERT_TRUE(mapping::write_file_atomically(file, mapping::encode_map(m.snapshot())));
}

// A test daemon's configuration: its NMEA output on any free port, since the default 10110 is
// one for the whole machine and tests run daemons side by side.
nlohmann::json config_of(nlohmann::json config) {
  config["nmea"]["port"] = 0;
  return config;
}

// Polls `done` (a request to the daemon) until it holds or `timeout` passes.
bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

}  // namespace

// The request of 4·10^12 cells as asked) is refused at once; requests each as big as
// allowed keep the query thread busy for seconds; SIGTERM still stops the daemon within 1 s,
// with the acquisition log finished and the map saved.
TEST(DaemonLimits, SigtermStopsWithinOneSecondWhateverTheMapApiIsDoing) {
  test::DaemonProcess d;
  write_wide_map(d.state_dir() / "map.cvm");
  ASSERT_TRUE(d.start(config_of(nlohmann::json::object()))) << d.error();
  auto api = d.connect();
  ASSERT_TRUE(api) << d.output();
  // The worker has loaded the map: its known extent is the wide one.
  std::optional<nlohmann::json> info;
  ASSERT_TRUE(eventually(
      [&] {
        info = api->request({{"cmd", "map_info"}}, "MAP_INFO");
        return info && !(*info)["bounds"].is_null();
      },
      10s))
      << d.output();
  EXPECT_NEAR((*info)["bounds"]["min"][0].get<double>(), -280.0, 1e-9);

  const auto t0 = Clock::now();
  auto refused = api->request({{"cmd", "slice"},
                               {"axis", "z"},
                               {"position", 0.05},
                               {"bounds", {-5000, -5000, 5000, 5000}},
                               {"factor", 1024}},
                              "ERROR");
  ASSERT_TRUE(refused);
  EXPECT_NE((*refused)["message"].get<std::string>().find("slice too costly"), std::string::npos)
      << refused->dump();
  EXPECT_LT(Clock::now() - t0, 2s);

  // Three clients, four big slices each (the per-client limit): seconds of queued work.
  std::vector<test::ApiTestClient> clients;
  const nlohmann::json big = {{"cmd", "slice"}, {"axis", "z"}, {"position", 0.05}, {"factor", 4}};
  for (int c = 0; c < 3; ++c) {
    auto client = d.connect();
    ASSERT_TRUE(client);
    for (int i = 0; i < 4; ++i) ASSERT_TRUE(client->send_line(big.dump()));
    clients.push_back(std::move(*client));
  }
  // A slice is running (the query thread took one), and the loop still answers.
  ASSERT_TRUE(eventually(
      [&] {
        const auto s = api->request({{"cmd", "status"}}, "STATUS");
        return s && (*s)["map_api"]["queries_waiting"].get<int>() < 12;
      },
      10s));
  const auto status = api->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(status);
  EXPECT_GE((*status)["map_api"]["queries_waiting"].get<int>(), 8) << status->dump();

  const auto sent = Clock::now();
  ASSERT_TRUE(d.process().signal(SIGTERM));
  const auto rc = d.process().wait_for(10s);
  const double took = std::chrono::duration<double>(Clock::now() - sent).count();
  std::printf("SIGTERM with %d slices waiting: stopped in %.3f s\n",
              (*status)["map_api"]["queries_waiting"].get<int>(), took);
  ASSERT_TRUE(rc) << d.output();
  EXPECT_EQ(*rc, 0);
  EXPECT_LT(took, 1.0) << d.output();

  const std::string out = d.output();
  EXPECT_NE(out.find("map stopped at version"), std::string::npos) << out;
  // The map was saved at stop (the file it replaced is kept as .prev).
  EXPECT_TRUE(fs::exists(d.state_dir() / "map.cvm.prev")) << out;
  EXPECT_TRUE(mapping::read_map_header(d.state_dir() / "map.cvm"));
  // The acquisition log was finished: footer, summary and all.
  const auto logs = test::log_files(d.state_dir() / "logs");
  ASSERT_EQ(logs.size(), 1u);
  EXPECT_TRUE(test::read_log(logs[0]).scan.complete);
}

// The API token is a secret: not in the acquisition log (which is copied about), not in `ps`
// for the CLI, and the daemon says when its configuration lets every user read it.
TEST(DaemonSecrets, TheTokenStaysOutOfLogsAndOffTheCommandLine) {
  test::DaemonProcess d;
  const std::string token = "k7Qx-not-for-the-log-3f9a";
  const fs::path config = d.dir() / "cavemapd.json";
  std::ofstream(config) << config_of({{"api", {{"token", token}}}}).dump();
  fs::permissions(config, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                              fs::perms::others_read);
  ASSERT_TRUE(d.start_file(config)) << d.error();
  ASSERT_TRUE(
      eventually([&] { return test::ApiTestClient::connect(d.port(), 100ms).has_value(); }, 10s));

  // The CLI: from the environment or a file; without either, the daemon's refusal.
  const std::vector<std::string> status = {"status", "--json", "--port", std::to_string(d.port())};
  int runs = 0;
  const auto run = [&](std::vector<std::string> args, const std::vector<std::string>& env, int rc) {
    std::vector<std::string> argv = {(test::bin_dir() / "cavemap").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const fs::path out = d.dir() / ("cli" + std::to_string(++runs) + ".out");
    auto c = sim::ChildProcess::spawn(argv, env, out);
    EXPECT_TRUE(c);
    EXPECT_EQ(c->wait_for(20s), std::optional<int>(rc)) << test::read_file(out);
    return test::read_file(out);
  };
  EXPECT_NE(run(status, {}, 1).find("a valid \"token\" is required"), std::string::npos);
  EXPECT_NE(run(status, {"CAVEMAP_TOKEN=" + token}, 0).find("\"class\": \"STATUS\""),
            std::string::npos);
  const fs::path token_file = d.dir() / "token";
  std::ofstream(token_file) << token << "\n";
  auto with_file = status;
  with_file.insert(with_file.end(), {"--token-file", token_file.string()});
  EXPECT_NE(run(with_file, {}, 0).find("\"class\": \"STATUS\""), std::string::npos);
  auto missing = status;
  missing.insert(missing.end(), {"--token-file", (d.dir() / "none").string()});
  EXPECT_NE(run(missing, {}, 1).find("cannot read a token"), std::string::npos);

  EXPECT_EQ(d.stop(), std::optional<int>(0));
  const std::string out = d.output();
  EXPECT_NE(out.find("holds api.token and every user of this machine may read it (mode 0644)"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find(token), std::string::npos) << "the journal shows the token";
  const auto logs = test::log_files(d.state_dir() / "logs");
  ASSERT_EQ(logs.size(), 1u);
  EXPECT_EQ(test::read_file(logs[0]).find(token), std::string::npos) << "the log holds the token";
  bool redacted = false;
  for (const auto& e : test::read_log(logs[0]).json("/cavemap/events")) {
    if (e["type"] == "config") redacted = e["config"]["api"]["token"] == "<redacted>";
  }
  EXPECT_TRUE(redacted);
  EXPECT_EQ(fs::status(logs[0]).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);

  // Readable by its owner and group only: no warning.
  fs::permissions(config, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  test::TempDir out_dir;
  auto check = sim::ChildProcess::spawn(
      {(test::bin_dir() / "cavemapd").string(), "--check-config", config.string()}, {},
      out_dir / "check.out");
  ASSERT_TRUE(check);
  EXPECT_EQ(check->wait_for(10s), std::optional<int>(0));
  EXPECT_EQ(test::read_file(out_dir / "check.out").find("warning"), std::string::npos)
      << test::read_file(out_dir / "check.out");
}

// Every connection slot held by idle clients (a stuck script, forgotten terminals): a fresh
// client still gets in, the longest-idle one making room; watching clients are never evicted.
TEST(DaemonConnections, IdleClientsInEverySlotDoNotLockOutAFreshOne) {
  test::DaemonProcess d;
  ASSERT_TRUE(d.start(config_of(nlohmann::json::object()))) << d.error();
  auto first = d.connect();
  ASSERT_TRUE(first) << d.output();
  ASSERT_TRUE(first->request({{"cmd", "watch"}, {"streams", {"device"}}}, "WATCH"));
  std::vector<test::ApiTestClient> idle;
  idle.push_back(std::move(*first));
  // The default limit fits a boat network with a browser viewer in several tabs.
  for (int i = 1; i < 64; ++i) {
    auto c = d.connect();
    ASSERT_TRUE(c) << "connection " << i << " refused below the default limit: " << d.output();
    idle.push_back(std::move(*c));
  }
  const std::vector<std::string> status = {(test::bin_dir() / "cavemap").string(), "status",
                                           "--json", "--port", std::to_string(d.port())};
  for (int round = 0; round < 3; ++round) {
    if (round > 0) {
      // Every slot held again (the one evicted last is gone), by the newest connection.
      auto c = d.connect();
      ASSERT_TRUE(c);
      idle.push_back(std::move(*c));
    }
    const fs::path out = d.dir() / ("status" + std::to_string(round) + ".out");
    auto cli = sim::ChildProcess::spawn(status, {}, out);
    ASSERT_TRUE(cli);
    ASSERT_EQ(cli->wait_for(20s), std::optional<int>(0)) << test::read_file(out);
    EXPECT_NE(test::read_file(out).find("\"evicted_clients\": " + std::to_string(round + 1)),
              std::string::npos)
        << test::read_file(out);
  }
  // The evicted were told why, in order: the longest idle first, never the watching one.
  for (int i = 1; i <= 3; ++i) {
    const auto why = idle[static_cast<std::size_t>(i)].read_json(2s);
    ASSERT_TRUE(why) << i;
    EXPECT_NE(why->value("message", "").find("closed to make room for a new client"),
              std::string::npos)
        << why->dump();
    EXPECT_TRUE(idle[static_cast<std::size_t>(i)].wait_closed(2s));
  }
  EXPECT_TRUE(idle[0].request({{"cmd", "version"}}, "VERSION"));
  EXPECT_EQ(d.stop(), std::optional<int>(0));
}

// Two devices on one port are refused by the config check, a symlink to the other's port
// included; a second daemon on the same devices neither binds the API nor takes any bytes.
TEST(DaemonDevices, OnePortOneDeviceOneDaemon) {
  test::TempDir dir;
  boost::asio::io_context io;
  auto sonar = sim::PtyEndpoint::create(io, {dir / "sonar", 0, 1 << 20});
  ASSERT_TRUE(sonar);
  fs::create_symlink(dir / "sonar", dir / "also-sonar");
  const auto raw = [](const fs::path& p) {
    return nlohmann::json{{"driver", "raw"}, {"path", p.string()}, {"reopen_max_ms", 100}};
  };
  const auto check = [&](const nlohmann::json& config) {
    const fs::path file = dir / "check.json";
    std::ofstream(file) << config.dump();
    const fs::path out = dir / "check.out";
    fs::remove(out);
    auto c = sim::ChildProcess::spawn(
        {(test::bin_dir() / "cavemapd").string(), "--check-config", file.string()}, {}, out);
    EXPECT_TRUE(c);
    EXPECT_EQ(c->wait_for(10s), std::optional<int>(2)) << test::read_file(out);
    return test::read_file(out);
  };
  std::string e =
      check({{"devices", {{"sonar", raw(dir / "sonar")}, {"rov", raw(dir / "sonar")}}}});
  EXPECT_NE(
      e.find("devices.rov.path: " + (dir / "sonar").string() + " is devices.sonar's port too"),
      std::string::npos)
      << e;
  e = check({{"devices", {{"sonar", raw(dir / "sonar")}, {"gps", raw(dir / "also-sonar")}}}});
  EXPECT_NE(e.find("devices.gps.path"), std::string::npos) << e;
  EXPECT_NE(e.find("(both are "), std::string::npos) << e;

  // The first daemon has the sonar; a second with the same config cannot bind the same port.
  test::DaemonProcess a;
  const nlohmann::json config = config_of({{"devices", {{"sonar", raw(dir / "sonar")}}}});
  ASSERT_TRUE(a.start(config)) << a.error();
  auto api = a.connect();
  ASSERT_TRUE(api) << a.output();
  ASSERT_TRUE(eventually(
      [&] {
        const auto s = api->request({{"cmd", "status"}}, "STATUS");
        return s && (*s)["devices"][0]["state"] != "absent";
      },
      10s));
  {
    const fs::path a_config = a.dir() / "cavemapd.json";
    test::TempDir b_state;
    const fs::path out = dir / "b.out";
    auto b = sim::ChildProcess::spawn(
        {(test::bin_dir() / "cavemapd").string(), "--config", a_config.string(), "--state-dir",
         b_state.path().string(), "--api-port", std::to_string(a.port())},
        {}, out);
    ASSERT_TRUE(b);
    const auto rc = b->wait_for(10s);
    ASSERT_TRUE(rc) << "a daemon that cannot bind its API port ran on: " << test::read_file(out);
    EXPECT_NE(*rc, 0);
    EXPECT_NE(test::read_file(out).find("cannot listen on 127.0.0.1:" + std::to_string(a.port())),
              std::string::npos)
        << test::read_file(out);
    EXPECT_EQ(test::read_file(out).find("opened"), std::string::npos) << test::read_file(out);
  }
  // A second one on another API port finds the sonar busy, and says who has it.
  test::DaemonProcess b;
  ASSERT_TRUE(b.start(config)) << b.error();
  auto b_api = b.connect();
  ASSERT_TRUE(b_api) << b.output();
  const std::string holder = "pid " + std::to_string(a.process().pid()) + " (cavemapd)";
  ASSERT_TRUE(eventually([&] { return b.output().find(holder) != std::string::npos; }, 10s))
      << b.output();
  const protocol::ByteVector bytes(4000, 0x5A);
  (*sonar)->write(bytes);
  ASSERT_TRUE(test::run_until(
      io, [&] { return (*sonar)->backlog() == 0; }, 5s));
  ASSERT_TRUE(eventually(
      [&] {
        const auto s = api->request({{"cmd", "status"}}, "STATUS");
        return s && (*s)["devices"][0]["bytes_in"] == bytes.size();
      },
      10s));
  const auto s = b_api->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(s);
  EXPECT_EQ((*s)["devices"][0]["bytes_in"], 0) << s->dump();
  EXPECT_NE((*s)["devices"][0]["message"].get<std::string>().find("busy"), std::string::npos)
      << s->dump();
  EXPECT_EQ(b.stop(), std::optional<int>(0));
  EXPECT_EQ(a.stop(), std::optional<int>(0));
}

// Reading the configuration has limits: /dev/zero, a FIFO and a directory are refused at
// once, naming what they are.
TEST(DaemonConfigFile, WhatIsNotASmallRegularFileIsRefusedAtOnce) {
  test::TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  for (const auto& [path, says] : std::vector<std::pair<fs::path, std::string>>{
           {"/dev/zero", "is a character device, not a regular file"},
           {dir / "fifo", "is a FIFO (named pipe), not a regular file"},
           {dir.path(), "is a directory, not a configuration file"}}) {
    for (const char* how : {"--check-config", "--config"}) {
      const fs::path out = dir / "out.txt";
      fs::remove(out);
      auto c = sim::ChildProcess::spawn(
          {(test::bin_dir() / "cavemapd").string(), how, path.string()}, {}, out);
      ASSERT_TRUE(c);
      const auto t0 = Clock::now();
      EXPECT_EQ(c->wait_for(10s), std::optional<int>(2)) << path << " " << how;
      EXPECT_LT(Clock::now() - t0, 5s) << path;
      EXPECT_NE(test::read_file(out).find(path.string() + ": " + says), std::string::npos)
          << test::read_file(out);
    }
  }
}

// `cavemap sim` leaves no links behind, whichever signal stops it.
TEST(SimCleanup, SigtermAndSigintRemoveThePtyLinks) {
  for (const int signo : {SIGTERM, SIGINT}) {
    test::TempDir dir;
    const fs::path ptys = dir / "ptys";
    auto sim = sim::ChildProcess::spawn({(test::bin_dir() / "cavemap").string(), "sim", "--survey",
                                         "short", "--pty-dir", ptys.string()},
                                        {}, dir / "sim.out");
    ASSERT_TRUE(sim);
    const auto all = [&] {
      for (const char* role : {"sonar", "rov", "tether", "gps"}) {
        std::error_code ec;
        if (!fs::is_symlink(ptys / role, ec)) return false;
      }
      return true;
    };
    ASSERT_TRUE(eventually(all, 20s)) << test::read_file(dir / "sim.out");
    ASSERT_TRUE(sim->signal(signo));
    EXPECT_EQ(sim->wait_for(10s), std::optional<int>(0)) << test::read_file(dir / "sim.out");
    for (const char* role : {"sonar", "rov", "tether", "gps"}) {
      std::error_code ec;
      EXPECT_FALSE(fs::exists(fs::symlink_status(ptys / role, ec))) << role << " " << signo;
    }
  }
}
