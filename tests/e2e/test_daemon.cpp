// The built cavemapd as a black box: start-up on the sample config, status over the API, clean
// stop on SIGTERM that does not wait for its clients, config errors with exit code 2, a device
// on a pty, API abuse.

#include <gtest/gtest.h>

#include <signal.h>

#include <fstream>
#include <thread>

#include "api_test_client.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "daemon_process.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

struct Daemon : test::DaemonProcess {
  void start(const std::filesystem::path& config) { ASSERT_TRUE(start_file(config)) << error(); }
  std::filesystem::path write_config(const std::string& text) {
    const auto p = dir() / "cavemapd.json";
    std::ofstream(p) << text;
    return p;
  }
};

int run_cavemapd(const std::vector<std::string>& args, const std::filesystem::path& output) {
  std::vector<std::string> argv = {(test::bin_dir() / "cavemapd").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  auto c = sim::ChildProcess::spawn(argv, {}, output);
  EXPECT_TRUE(c);
  auto rc = c->wait_for(10s);
  EXPECT_TRUE(rc.has_value());
  return rc.value_or(-1);
}

}  // namespace

// Stopping never waits on a client: one stays connected, watching, and never reads. The stop is
// judged by its order (the stop is logged, then the end; the client's connection is closed by
// the daemon, not by the client) and by the unit's TimeoutStopSec (10 s), after which systemd
// would kill it, not by a duration a loaded machine stretches.
TEST(Daemon, StartsOnTheSampleConfigAndStopsCleanlyOnSigterm) {
  Daemon d;
  d.start(test::source_dir() / "systemd/cavemapd.sample.json");
  auto client = test::ApiTestClient::connect(d.port(), 10s);
  ASSERT_TRUE(client) << test::read_file(d.log_file());
  auto greeting = client->read_json();
  ASSERT_TRUE(greeting);
  EXPECT_EQ((*greeting)["class"], "VERSION");
  EXPECT_EQ((*greeting)["proto_major"], 1);
  auto status = client->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(status);
  ASSERT_EQ((*status)["devices"].size(), 4u);
  for (const auto& dev : (*status)["devices"]) {
    EXPECT_EQ(dev["state"], "absent") << dev.dump();  // no devices on this machine
  }
  ASSERT_TRUE(client->request({{"cmd", "watch"}, {"streams", "all"}}, "WATCH"));
  ASSERT_TRUE(d.process().signal(SIGTERM));
  EXPECT_EQ(d.process().wait_for(10s), std::optional<int>(0));
  EXPECT_TRUE(client->wait_closed(5s)) << "the daemon closes its clients' connections";
  const std::string log = test::read_file(d.log_file());
  const auto stopping = log.find("SIGTERM: stopping");
  const auto stopped = log.find("[core] stopped");
  ASSERT_NE(stopping, std::string::npos) << log;
  ASSERT_NE(stopped, std::string::npos) << log;
  EXPECT_LT(stopping, stopped) << log;
}

// On --api-port 0 (every test daemon's) the kernel chooses the port and the daemon says which
// in state_dir/api.port while it runs (docs/api.md, "Which port").
TEST(Daemon, ListensOnThePortTheKernelChoseAndSaysWhich) {
  Daemon d;
  d.start(test::source_dir() / "systemd/cavemapd.sample.json");
  const unsigned port = d.port();
  ASSERT_NE(port, 0u) << d.error() << "\n" << d.output();
  EXPECT_EQ(test::read_file(d.state_dir() / "api.port"), std::to_string(port) + "\n");
  EXPECT_NE(d.output().find("listening on 127.0.0.1:" + std::to_string(port)), std::string::npos)
      << d.output();
  ASSERT_TRUE(d.connect()) << d.output();
  EXPECT_EQ(d.stop(), std::optional<int>(0));
  EXPECT_FALSE(std::filesystem::exists(d.state_dir() / "api.port"))
      << "a stopped daemon's port file is removed";
}

TEST(Daemon, SigintAlsoStopsCleanly) {
  Daemon d;
  d.start(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(test::ApiTestClient::connect(d.port(), 10s));
  ASSERT_TRUE(d.process().signal(SIGINT));
  EXPECT_EQ(d.process().wait_for(3s), std::optional<int>(0));
}

TEST(Daemon, SighupDoesNotStopIt) {
  Daemon d;
  d.start(test::source_dir() / "systemd/cavemapd.sample.json");
  auto client = test::ApiTestClient::connect(d.port(), 10s);
  ASSERT_TRUE(client);
  ASSERT_TRUE(d.process().signal(SIGHUP));
  EXPECT_TRUE(client->request({{"cmd", "version"}}, "VERSION"));
  EXPECT_TRUE(d.process().running());
}

TEST(Daemon, BrokenConfigExitsWithCodeTwoNamingTheKey) {
  Daemon d;
  const auto config = d.write_config(R"({"devices":{"sonar":{"baud":115201}}})");
  EXPECT_EQ(run_cavemapd({"--config", config.string()}, d.log_file()), 2);
  const std::string out = test::read_file(d.log_file());
  EXPECT_NE(out.find("devices.sonar.baud: 115201 is not a supported baud rate"), std::string::npos)
      << out;
}

TEST(Daemon, CheckConfigValidatesWithoutStarting) {
  Daemon d;
  EXPECT_EQ(run_cavemapd(
                {"--check-config", (test::source_dir() / "systemd/cavemapd.sample.json").string()},
                d.log_file()),
            0);
  EXPECT_NE(test::read_file(d.log_file()).find("configuration is valid (4 devices enabled)"),
            std::string::npos);
  const auto bad = d.write_config(R"({"api":{"bind":"0.0.0.0"}})");
  EXPECT_EQ(run_cavemapd({"--check-config", bad.string()}, d.log_file()), 2);
  EXPECT_NE(test::read_file(d.log_file()).find("api.token: required"), std::string::npos);
  EXPECT_EQ(run_cavemapd({"--config", (d.dir() / "missing.json").string()}, d.log_file()), 2);
  EXPECT_EQ(run_cavemapd({"--no-such-flag"}, d.log_file()), 2);
}

TEST(Daemon, RecordsADeviceOnAPty) {
  Daemon d;
  boost::asio::io_context io;
  auto dev = sim::PtyEndpoint::create(io, {d.dir() / "sonar", 0, 1 << 20});
  ASSERT_TRUE(dev);
  const auto config = d.write_config(R"({"devices":{"sonar":{"driver":"raw","path":")" +
                                     (d.dir() / "sonar").string() + R"("}}})");
  d.start(config);
  auto client = test::ApiTestClient::connect(d.port(), 10s);
  ASSERT_TRUE(client) << test::read_file(d.log_file());
  const protocol::ByteVector bytes(300, 0x42);
  // Repeat until the daemon has opened the port and counts what it reads.
  nlohmann::json sonar;
  const bool ok = test::run_until(
      io,
      [&] {
        (*dev)->write(bytes);
        // Handed to the kernel before asking (what the daemon has not opened yet is lost).
        test::run_until(
            io, [&] { return (*dev)->backlog() == 0; }, 1s);
        auto s = client->request({{"cmd", "devices"}}, "DEVICES");
        if (!s) return false;
        sonar = (*s)["devices"][0];
        return sonar["state"] == "streaming" && sonar["bytes_in"].get<int>() >= 300;
      },
      10s);
  ASSERT_TRUE(ok) << sonar.dump() << "\n" << test::read_file(d.log_file());
  EXPECT_EQ(sonar["name"], "sonar");
  EXPECT_EQ(sonar["driver"], "raw");
  // Pull the cable: the daemon keeps running and reports the device absent.
  (*dev)->hangup();
  const bool absent = test::run_until(
      io,
      [&] {
        auto s = client->request({{"cmd", "devices"}}, "DEVICES");
        return s && (*s)["devices"][0]["state"] == "absent";
      },
      5s);
  EXPECT_TRUE(absent);
  EXPECT_TRUE(d.process().running());
}

TEST(Daemon, BadRequestsGetErrorsAndTheConnectionStaysOpen) {
  Daemon d;
  const auto config = d.write_config(R"({"api":{"max_line_bytes":1024,"max_clients":3}})");
  d.start(config);
  auto client = test::ApiTestClient::connect(d.port(), 10s);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->read_json());  // greeting
  for (const std::string& bad :
       std::vector<std::string>{"not json", "[1,2]", R"({"nocmd":1})", R"({"cmd":"fly"})",
                                R"({"cmd":5})", std::string(5000, 'x')}) {
    ASSERT_TRUE(client->send_line(bad));
    auto reply = client->read_json();
    ASSERT_TRUE(reply) << bad.substr(0, 40);
    EXPECT_EQ((*reply)["class"], "ERROR") << reply->dump();
    EXPECT_FALSE((*reply)["message"].get<std::string>().empty());
  }
  EXPECT_TRUE(client->request({{"cmd", "status"}}, "STATUS"));
  // The client limit: the 4th connection gets an ERROR and is closed.
  auto c2 = test::ApiTestClient::connect(d.port(), 2s);
  auto c3 = test::ApiTestClient::connect(d.port(), 2s);
  ASSERT_TRUE(c2 && c3);
  ASSERT_TRUE(c2->read_json() && c3->read_json());
  auto c4 = test::ApiTestClient::connect(d.port(), 2s);
  ASSERT_TRUE(c4);
  auto refused = c4->read_json();
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["class"], "ERROR");
  EXPECT_TRUE(c4->wait_closed(3s));
}

TEST(Daemon, TokenIsRequiredWhenConfigured) {
  Daemon d;
  const auto config = d.write_config(R"({"api":{"token":"sesame"}})");
  d.start(config);
  auto client = test::ApiTestClient::connect(d.port(), 10s);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->read_json());
  auto denied = client->request({{"cmd", "status"}}, "ERROR");
  ASSERT_TRUE(denied);
  EXPECT_NE((*denied)["message"].get<std::string>().find("token"), std::string::npos);
  EXPECT_TRUE(client->request({{"cmd", "status"}, {"token", "sesame"}}, "STATUS"));
}

TEST(Daemon, WatchStreamsDeviceEvents) {
  Daemon d;
  const auto path = d.dir() / "gps";
  const auto config =
      d.write_config(R"({"devices":{"gps":{"driver":"raw","path":")" + path.string() + R"("}}})");
  d.start(config);
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  auto w = client->request({{"cmd", "watch"}, {"streams", {"device"}}}, "WATCH");
  ASSERT_TRUE(w);
  boost::asio::io_context io;
  auto dev = sim::PtyEndpoint::create(io, {path, 0, 1 << 16});
  ASSERT_TRUE(dev);
  std::vector<std::string> states;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while ((states.empty() || states.back() != "streaming") &&
         std::chrono::steady_clock::now() < deadline) {
    (*dev)->write(protocol::as_bytes("$GPxxx\r\n"));
    test::run_until(
        io, [&] { return (*dev)->backlog() == 0; }, 1s);
    if (auto e = client->read_json(200ms)) {
      EXPECT_EQ((*e)["class"], "DEVICE");
      EXPECT_EQ((*e)["device"], "gps");
      EXPECT_TRUE((*e)["time"].is_number());
      states.push_back((*e)["state"]);
    }
  }
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back(), "streaming");
  EXPECT_NE(std::find(states.begin(), states.end(), "opening"), states.end());
}

TEST(Daemon, CliStatusAndWatchTalkToTheDaemon) {
  Daemon d;
  d.start(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(d.connect()) << d.output();
  const auto out = d.dir() / "cli.txt";
  const std::string port = std::to_string(d.port());
  auto run = [&](std::vector<std::string> args) {
    args.insert(args.begin(), (test::bin_dir() / "cavemap").string());
    std::filesystem::remove(out);
    auto c = sim::ChildProcess::spawn(args, {}, out);
    EXPECT_TRUE(c);
    return c->wait_for(10s).value_or(-1);
  };
  EXPECT_EQ(run({"status", "--port", port}), 0);
  std::string text = test::read_file(out);
  EXPECT_NE(text.find("sonar"), std::string::npos) << text;
  EXPECT_NE(text.find("absent"), std::string::npos) << text;
  EXPECT_EQ(run({"status", "--port", port, "--json"}), 0);
  auto j = nlohmann::json::parse(test::read_file(out), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["class"], "STATUS");
  // watch with nothing happening stops at --seconds.
  EXPECT_EQ(run({"watch", "--port", port, "--streams", "device", "--seconds", "0.5"}), 0);
  // Unknown streams and unreachable daemons are one-line errors.
  EXPECT_EQ(run({"watch", "--port", port, "--streams", "sonarr", "--seconds", "1"}), 1);
  EXPECT_NE(test::read_file(out).find("unknown stream \"sonarr\""), std::string::npos);
  const test::RefusingPort nobody;
  EXPECT_EQ(run({"status", "--port", std::to_string(nobody.port())}), 1);
  EXPECT_NE(test::read_file(out).find("cannot reach cavemapd"), std::string::npos);
}
