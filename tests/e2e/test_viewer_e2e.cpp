// The live viewer end to end: `cavemap sim` (the pool survey on pseudo-terminals) and a real
// cavemapd, then
//   - Debian's Chromium, headless, driven by playwright-core (tests/node/viewer_page.mjs), loads
//     the page: the map has cells, the ROV moved, the canvas is not blank, the page's status line
//     and device panel say what `cavemap status` says; the screenshot is kept as an artefact;
//   - an independent Foxglove client (@foxglove/ws-protocol, tests/node/foxglove_client.mjs)
//     subscribes, decodes every channel by Foxglove's own schemas, unsubscribes, and its bad
//     requests are refused without dropping anyone;
//   - hostile input on the HTTP port: bad requests, huge headers, path traversal, a request that
//     never ends, 100 connections, a WebSocket that never reads: answered or refused, never a
//     crash or a stall, and the daemon stops at once with them still connected;
//   - the acquisition log has the Foxglove channels, with Foxglove's schema names, and
//     @mcap/core reads it.
// One survey for all of them (WHOLE in CMake): the cases run in order, the last stops it.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/sim/child_process.hpp"
#include "daemon_process.hpp"
#include "mcap_check.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// A raw TCP connection to 127.0.0.1:port with deadlines.
class Raw {
 public:
  explicit Raw(unsigned port, int rcvbuf = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~Raw() {
    if (fd_ >= 0) ::close(fd_);
  }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }
  bool send(std::string_view s) {
    while (!s.empty()) {
      const ssize_t n = ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL);
      if (n <= 0) return false;
      s.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }
  // Everything until the peer closes, `until` appears, or the timeout.
  std::string read(std::chrono::milliseconds timeout, std::string_view until = {}) {
    std::string out;
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (::poll(&p, 1, static_cast<int>(std::max<long>(left.count(), 1))) <= 0) break;
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
        break;
      }
      out.append(buf, static_cast<std::size_t>(n));
      if (!until.empty() && out.find(until) != std::string::npos) break;
    }
    return out;
  }
  // Whether the peer closed within the timeout (reading and discarding what comes first).
  bool closed_within(std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (!closed_ && Clock::now() < end) read(std::chrono::milliseconds(200));
    return closed_;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  bool closed_ = false;
};

// One WebSocket text frame as a client must send it (masked, RFC 6455 section 5.3).
std::string client_text_frame(std::string_view payload) {
  std::string frame;
  frame += static_cast<char>(0x81);  // FIN, text
  if (payload.size() < 126) {
    frame += static_cast<char>(0x80 | payload.size());
  } else {
    frame += static_cast<char>(0x80 | 126);
    frame += static_cast<char>((payload.size() >> 8) & 0xff);
    frame += static_cast<char>(payload.size() & 0xff);
  }
  const std::array<unsigned char, 4> key = {0x37, 0xfa, 0x21, 0x3d};
  for (const unsigned char k : key) frame += static_cast<char>(k);
  for (std::size_t i = 0; i < payload.size(); ++i) {
    frame += static_cast<char>(static_cast<unsigned char>(payload[i]) ^ key[i % 4]);
  }
  return frame;
}

std::string status_of(const std::string& response) {
  return response.substr(0, response.find("\r\n"));
}

// The node.js the tests use (Debian's or the machine's), or empty.
fs::path node_binary() {
  for (const char* d : {"/usr/bin", "/usr/local/bin"}) {
    if (fs::exists(fs::path(d) / "node")) return fs::path(d) / "node";
  }
  return {};
}

// Runs `node tests/node/<script> args...`; returns its last stdout line as JSON and its code.
std::pair<nlohmann::json, int> run_node(const std::string& script,
                                        const std::vector<std::string>& args, const fs::path& out,
                                        std::chrono::seconds limit) {
  const fs::path node = node_binary();
  EXPECT_FALSE(node.empty()) << "node is not installed (./setup.sh deps installs it)";
  if (node.empty()) return {nullptr, -1};
  EXPECT_TRUE(fs::exists(test::source_dir() / "tests/node/node_modules/playwright-core"))
      << "tests/node's packages are missing: run `npm ci` in tests/node (./setup.sh test does)";
  std::vector<std::string> argv = {node.string(),
                                   (test::source_dir() / "tests/node" / script).string()};
  argv.insert(argv.end(), args.begin(), args.end());
  auto child = sim::ChildProcess::spawn(argv, {}, out);
  EXPECT_TRUE(child) << (child ? "" : child.error());
  if (!child) return {nullptr, -1};
  auto rc = child->wait_for(limit);
  if (!rc) {
    child->signal(SIGKILL);
    rc = child->wait_for(5s);
    ADD_FAILURE() << script << " did not finish within " << limit.count() << " s";
  }
  const std::string text = test::read_file(out);
  nlohmann::json last;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto nl = text.find('\n', start);
    const std::string line =
        text.substr(start, nl == std::string::npos ? std::string::npos : nl - start);
    if (!line.empty() && line.front() == '{') {
      auto j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_discarded()) last = std::move(j);
    }
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return {last, rc.value_or(-1)};
}

struct Survey {
  test::TempDir dir;
  std::optional<sim::ChildProcess> sim;
  test::DaemonProcess daemon;
  unsigned http_port = 0;
  bool stopped = false;
};

// Where artefacts (the screenshot) stay after the test: beside the build's binaries.
fs::path artefact_dir() {
  const fs::path d = test::bin_dir().parent_path() / "test-artifacts";
  fs::create_directories(d);
  return d;
}

}  // namespace

class ViewerE2e : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_ = std::make_unique<Survey>();
    Survey& s = *s_;
    const fs::path cfg = s.dir / "sim.json";
    // Six times real time: the first mounting's horizontal scans take about 30 s.
    auto sim =
        sim::ChildProcess::spawn({(test::bin_dir() / "cavemap").string(), "sim", "--world", "pool",
                                  "--survey", "short", "--pty-dir", (s.dir / "pty").string(),
                                  "--speed", "6", "--config-out", cfg.string(), "--linger", "120"},
                                 {}, s.dir / "sim.log");
    ASSERT_TRUE(sim) << sim.error();
    s.sim.emplace(std::move(*sim));
    for (const auto end = Clock::now() + 20s; !fs::exists(cfg) && Clock::now() < end;) {
      std::this_thread::sleep_for(50ms);
    }
    std::this_thread::sleep_for(200ms);  // the file is written whole before the devices start
    std::ifstream in(cfg);
    nlohmann::json config = nlohmann::json::parse(in, nullptr, false);
    ASSERT_TRUE(config.is_object()) << test::read_file(s.dir / "sim.log");
    config["acquisition_log"]["directory"] = (s.dir / "logs").string();
    config["acquisition_log"]["foxglove_map_interval_s"] = 5;
    // Short limits, so that a stalled client and an unfinished request are dropped in seconds.
    config["api"]["http"] = {{"write_timeout_s", 3},
                             {"idle_timeout_s", 2},
                             {"max_queue_mb", 4},
                             {"update_interval_ms", 250}};
    ASSERT_TRUE(s.daemon.start(config)) << s.daemon.error();
    auto client = s.daemon.connect();
    ASSERT_TRUE(client) << s.daemon.output();
    // Ready when the map has bricks, the pose is known and the viewer listens.
    const auto end = Clock::now() + 45s;
    nlohmann::json st;
    while (Clock::now() < end) {
      auto r = client->request({{"cmd", "status"}}, "STATUS");
      if (r) st = *r;
      const bool map = st.contains("map") && st["map"].value("bricks", 0) > 20;
      const bool pose = st.contains("pose") && st["pose"]["state"].value("known", false);
      if (st.contains("viewer")) s.http_port = st["viewer"]["http"].value("port", 0u);
      if (map && pose && s.http_port != 0) break;
      std::this_thread::sleep_for(250ms);
    }
    ASSERT_NE(s.http_port, 0u) << st.dump() << "\n" << s.daemon.output();
  }

  static void TearDownTestSuite() {
    if (s_ && !s_->stopped) s_->daemon.stop(10s);
    if (s_ && s_->sim) {
      s_->sim->signal(SIGTERM);
      s_->sim->wait_for(10s);
    }
    s_.reset();
  }

  static nlohmann::json daemon_status() {
    auto c = s_->daemon.connect(5s);
    if (!c) return nullptr;
    auto r = c->request({{"cmd", "status"}}, "STATUS");
    return r ? *r : nlohmann::json(nullptr);
  }

  static inline std::unique_ptr<Survey> s_;
};

TEST_F(ViewerE2e, ChromiumShowsTheMapTheRovAndTheStatusOfCavemapStatus) {
  ASSERT_TRUE(s_ && s_->http_port);
  ASSERT_TRUE(fs::exists("/usr/bin/chromium"))
      << "Debian's chromium is missing: ./setup.sh test installs it";
  const fs::path shot = artefact_dir() / "viewer-live.png";
  const auto [r, rc] =
      run_node("viewer_page.mjs",
               {fmt::format("http://127.0.0.1:{}/", s_->http_port), shot.string(), "40000"},
               s_->dir / "page.out", 90s);
  ASSERT_EQ(rc, 0) << test::read_file(s_->dir / "page.out");
  std::printf("screenshot: %s\n", shot.c_str());
  ASSERT_TRUE(r.is_object());
  EXPECT_TRUE(r["page_errors"].empty()) << r.dump();
  const auto& stats = r["stats"];
  EXPECT_GT(stats["cells"].get<int>(), 500) << r.dump();
  EXPECT_TRUE(stats["rovMoved"].get<bool>());
  EXPECT_GT(stats["trackPoints"].get<int>(), 2);
  EXPECT_GT(stats["beams"].get<int>(), 0);
  EXPECT_TRUE(stats["slice"].is_object()) << "the slice panel got a slice";
  // Not blank: the map's colour ramp, the grid, the beam and the ROV make many colours.
  EXPECT_GT(r["canvas"]["distinct_colours"].get<int>(), 200) << r["canvas"].dump();
  EXPECT_GT(r["canvas"]["foreground_share"].get<double>(), 0.05) << r["canvas"].dump();
  EXPECT_TRUE(fs::exists(shot) && fs::file_size(shot) > 20'000);

  // The page's status line and device panel against `cavemap status --json`.
  const std::string status_text = test::run_cavemap(
      {"status", "--json", "--port", std::to_string(s_->daemon.port())}, s_->dir / "status.out");
  const auto status = nlohmann::json::parse(status_text, nullptr, false);
  ASSERT_TRUE(status.is_object()) << status_text;
  const std::string line = stats["statusLine"].get<std::string>();
  std::set<std::pair<std::string, std::string>> from_status, from_page;
  for (const auto& d : status["devices"]) {
    from_status.insert({d["name"].get<std::string>(), d["state"].get<std::string>()});
    EXPECT_NE(line.find(d["name"].get<std::string>() + " " + d["state"].get<std::string>()),
              std::string::npos)
        << line;
  }
  for (const auto& row : r["device_rows"]) {
    from_page.insert({row[0].get<std::string>(), row[1].get<std::string>()});
  }
  EXPECT_EQ(from_page, from_status);
  EXPECT_EQ(from_status.size(), 4u);
  EXPECT_NE(line.find("log " + status["log"]["state"].get<std::string>()), std::string::npos)
      << line;
  EXPECT_NE(line.find("pose σ"), std::string::npos) << line;
}

TEST_F(ViewerE2e, AFoxgloveClientDecodesEveryChannelAndBadRequestsHurtNoOne) {
  ASSERT_TRUE(s_ && s_->http_port);
  const auto [r, rc] =
      run_node("foxglove_client.mjs", {fmt::format("ws://127.0.0.1:{}/", s_->http_port), "30000"},
               s_->dir / "foxglove.out", 90s);
  EXPECT_EQ(rc, 0) << test::read_file(s_->dir / "foxglove.out");
  ASSERT_TRUE(r.is_object()) << test::read_file(s_->dir / "foxglove.out");
  EXPECT_TRUE(r["failures"].empty()) << r.dump(1);
  EXPECT_GT(r.value("cloud_points", 0), 100);
  EXPECT_EQ(r["second_protocol"], "foxglove.sdk.v1");
  EXPECT_EQ(r["oversized_close_code"], 1009);
}

TEST_F(ViewerE2e, HostileHttpInputIsAnsweredOrRefusedNeverAStall) {
  ASSERT_TRUE(s_ && s_->http_port);
  const unsigned port = s_->http_port;
  const auto ask = [&](std::string_view request) {
    Raw c(port);
    EXPECT_TRUE(c.ok());
    c.send(request);
    return c.read(5s);
  };
  EXPECT_EQ(status_of(ask("GARBAGE\r\n\r\n")).substr(0, 12), "HTTP/1.1 400");
  EXPECT_EQ(status_of(ask("GET / HTTP/1.1\r\nX-Big: " + std::string(20000, 'a') + "\r\n\r\n"))
                .substr(0, 12),
            "HTTP/1.1 431");
  for (const char* path : {"/../../etc/passwd", "/three/../../../../etc/passwd",
                           "/%2e%2e/%2e%2e/etc/passwd", "/three/../viewer.js/../../etc/shadow"}) {
    const std::string res = ask(fmt::format("GET {} HTTP/1.1\r\nHost: x\r\n\r\n", path));
    EXPECT_EQ(status_of(res).substr(0, 12), "HTTP/1.1 404") << path;
    EXPECT_EQ(res.find("root:"), std::string::npos) << path;
  }
  EXPECT_EQ(status_of(ask("GET relative HTTP/1.1\r\n\r\n")).substr(0, 12), "HTTP/1.1 400");
  EXPECT_EQ(status_of(ask("GET /" + std::string(4000, 'x') + " HTTP/1.1\r\n\r\n")).substr(0, 12),
            "HTTP/1.1 414");
  EXPECT_EQ(status_of(ask("POST / HTTP/1.1\r\nContent-Length: 5\r\n\r\nhello")).substr(0, 12),
            "HTTP/1.1 413");
  EXPECT_EQ(status_of(ask("DELETE / HTTP/1.1\r\n\r\n")).substr(0, 12), "HTTP/1.1 405");
  EXPECT_EQ(status_of(ask("GET /nowhere HTTP/1.1\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
                          "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: "
                          "dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"))
                .substr(0, 12),
            "HTTP/1.1 404");
  const std::string bad_ws =
      ask("GET /ws HTTP/1.1\r\nConnection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: "
          "7\r\n\r\n");
  EXPECT_EQ(bad_ws.substr(0, 10), "HTTP/1.1 4") << "a broken handshake is declined";
  const std::string head = ask("HEAD /viewer.js HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(status_of(head), "HTTP/1.1 200 OK");
  EXPECT_NE(head.find("Content-Length: "), std::string::npos);

  // A request that never ends is closed after api.http.idle_timeout_s (2 s here).
  {
    Raw slow(port);
    slow.send("GET / HTTP/1.1\r\nHost: x\r\n");
    EXPECT_TRUE(slow.closed_within(6s));
  }

  // 100 connections at once: each is answered (200) or refused (503, or closed), and the
  // server serves normally once they are gone.
  {
    std::vector<std::unique_ptr<Raw>> many;
    for (int i = 0; i < 100; ++i) many.push_back(std::make_unique<Raw>(port));
    int ok = 0, refused = 0;
    for (auto& c : many)
      c->send("GET /viewer.css HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    for (auto& c : many) {
      const std::string res = c->read(10s);
      if (res.starts_with("HTTP/1.1 200")) {
        ++ok;
      } else if (res.empty() || res.starts_with("HTTP/1.1 503")) {
        ++refused;
      } else {
        ADD_FAILURE() << "unexpected answer: " << status_of(res);
      }
    }
    EXPECT_EQ(ok + refused, 100);
    EXPECT_GE(ok, 1);
  }
  const auto t0 = Clock::now();
  EXPECT_EQ(status_of(ask("GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")),
            "HTTP/1.1 200 OK");
  EXPECT_LT(Clock::now() - t0, 1s);
}

TEST_F(ViewerE2e, AWebSocketThatNeverReadsIsDroppedWhileTheMapGoesOn) {
  ASSERT_TRUE(s_ && s_->http_port);
  const auto before = daemon_status();
  ASSERT_TRUE(before.is_object());
  const auto dropped0 = before["viewer"]["http"].value("dropped_slow", 0ULL);
  // A page's WebSocket with a tiny receive buffer that is never read. What it is owed must
  // outgrow the socket's buffers whatever the map's size (a sanitizer build maps far less in the
  // same time), so it also asks for a slice plane every quarter second, as a page does while
  // its user drags the plane: the daemon must give up on it rather than queue without end.
  Raw stalled(s_->http_port, 4096);
  ASSERT_TRUE(stalled.ok());
  stalled.send(
      "GET /ws HTTP/1.1\r\nHost: x\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
      "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n");
  const std::string hs = stalled.read(5s, "\r\n\r\n");
  ASSERT_EQ(status_of(hs).substr(0, 12), "HTTP/1.1 101") << hs;
  nlohmann::json st;
  const auto end = Clock::now() + 20s;
  const std::string slice_request =
      client_text_frame(R"({"type":"slice","axis":"z","position":-1.0})");
  const auto asked = Clock::now();
  int requests = 0;
  while (Clock::now() < end) {
    st = daemon_status();
    if (st.is_object() && st["viewer"]["http"].value("dropped_slow", 0ULL) > dropped0) break;
    stalled.send(slice_request);  // fails once the daemon has closed it: nothing to do then
    ++requests;
    std::this_thread::sleep_for(250ms);
  }
  std::printf("the stalled page was dropped after %.1f s and %d slice requests\n",
              std::chrono::duration<double>(Clock::now() - asked).count(), requests);
  ASSERT_TRUE(st.is_object());
  EXPECT_GT(st["viewer"]["http"].value("dropped_slow", 0ULL), dropped0) << st["viewer"].dump();
  EXPECT_GT(st["map"]["version"].get<std::uint64_t>(),
            before["map"]["version"].get<std::uint64_t>())
      << "the map kept integrating";
  EXPECT_EQ(st["map"]["rays"]["dropped"], 0);
  for (const auto& d : st["devices"]) EXPECT_EQ(d["state"], "streaming") << d.dump();
}

TEST_F(ViewerE2e, StopNeverWaitsOnAClientAndTheLogHasFoxgloveChannels) {
  ASSERT_TRUE(s_ && s_->http_port);
  // Let the log take one map cloud on its interval (5 s here) besides the one at stop.
  std::this_thread::sleep_for(3s);
  // Connected while the daemon stops: a WebSocket that never reads and a half request.
  Raw stalled(s_->http_port, 4096);
  stalled.send(
      "GET /ws HTTP/1.1\r\nHost: x\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
      "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n");
  Raw half(s_->http_port);
  half.send("GET / HTTP/1.1\r\n");
  std::this_thread::sleep_for(300ms);
  const auto t0 = Clock::now();
  const auto rc = s_->daemon.stop(20s);
  const double stop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  s_->stopped = true;
  ASSERT_TRUE(rc) << "cavemapd did not stop within 20 s";
  EXPECT_EQ(*rc, 0) << s_->daemon.output();
  std::printf("cavemapd stopped in %.2f s with two clients connected\n", stop_s);
  // The daemon times each part of its stop. What a client could delay is the HTTP server's
  // own stop; the rest is the daemon's work (the map saved, its last cloud logged), which an
  // unoptimised sanitizer build on a loaded machine takes seconds over.
  std::optional<double> server_stop_ms;
  std::optional<int> closed;
  std::istringstream lines(s_->daemon.output());
  for (std::string line; std::getline(lines, line);) {
    if (line.find("stopp") != std::string::npos) std::printf("  %s\n", line.c_str());
    const auto at = line.find("http server stopped in ");
    if (at == std::string::npos) continue;
    double ms = 0;
    int n = 0;
    if (std::sscanf(line.c_str() + at, "http server stopped in %lf ms, %d connections", &ms, &n) ==
        2) {
      server_stop_ms = ms;
      closed = n;
    }
  }
  ASSERT_TRUE(server_stop_ms) << "the daemon did not say how long its HTTP server took to stop";
  EXPECT_LT(*server_stop_ms, 500.0);
  EXPECT_GE(closed.value_or(0), 2) << "both clients were still connected when it stopped";
  EXPECT_LT(stop_s, test::kAddressSanitized ? 15.0 : 5.0);

  const auto files = test::log_files(s_->dir / "logs");
  ASSERT_FALSE(files.empty());
  std::map<std::string, std::size_t> counts;
  for (const fs::path& f : files) {
    const test::LogContents log = test::read_log(f);
    EXPECT_TRUE(log.scan.complete) << f;
    for (const auto& [id, ch] : log.scan.channels) {
      const bool foxglove_topic = ch.topic == "/map/points" || ch.topic == "/map/slice" ||
                                  ch.topic.starts_with("/pose/") || ch.topic == "/gps/location";
      if (!foxglove_topic) continue;
      ASSERT_TRUE(log.scan.schemas.count(ch.schema_id)) << ch.topic;
      const auto& schema = log.scan.schemas.at(ch.schema_id);
      EXPECT_EQ(ch.message_encoding, "json") << ch.topic;
      EXPECT_EQ(schema.encoding, "jsonschema") << ch.topic;
      const std::string expected = ch.topic == "/map/points"        ? "foxglove.PointCloud"
                                   : ch.topic == "/map/slice"       ? "foxglove.Grid"
                                   : ch.topic.ends_with("location") ? "foxglove.LocationFix"
                                                                    : "foxglove.SceneUpdate";
      EXPECT_EQ(schema.name, expected) << ch.topic;
    }
    for (const auto& [topic, pieces] : log.topics) counts[topic] += pieces.size();
    for (const auto& j : log.json("/pose/scene")) EXPECT_TRUE(j.contains("entities"));
    test::expect_mcap_core_agrees(f);
  }
  for (const char* t : {"/map/points", "/map/slice", "/pose/scene", "/pose/track", "/pose/location",
                        "/gps/location"}) {
    EXPECT_GT(counts[t], 0u) << t;
  }
  EXPECT_GE(counts["/map/points"], 2u) << "one on the interval, one at stop";
}
