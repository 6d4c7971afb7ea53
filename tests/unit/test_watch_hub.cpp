// The API's watch streams, in process: a real ApiServer on loopback with its loop on a thread,
// real TCP clients. Rates are honoured, unknown streams refused, and a client that never reads
// is dropped without holding anything else up.

#include <gtest/gtest.h>
#include <sys/socket.h>

#include <future>
#include <thread>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>

#include "api_test_client.hpp"
#include "cavemap/daemon/watch_hub.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

struct Hub : testing::Test {
  boost::asio::io_context io;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard =
      boost::asio::make_work_guard(io);
  std::unique_ptr<daemon::ApiServer> api;
  std::unique_ptr<daemon::WatchHub> hub;
  std::thread loop;

  // Runs fn on the loop thread and waits for it: the server is single-threaded by design.
  template <class F>
  auto on_loop(F fn) {
    std::packaged_task<decltype(fn())()> task(std::move(fn));
    auto result = task.get_future();
    boost::asio::post(io, [&task] { task(); });
    return result.get();
  }
  void SetUp() override {
    daemon::ApiConfig c;
    c.port = 0;
    c.max_queue_bytes = 256 * 1024;
    api = std::make_unique<daemon::ApiServer>(io, c, nlohmann::json{{"class", "VERSION"}});
    hub = std::make_unique<daemon::WatchHub>(*api);
    hub->add_stream("device", 0, 0, "every event");
    hub->add_stream("ping", 20, 5, "rate limited");
    api->start();
    loop = std::thread([this] { io.run(); });
  }
  void TearDown() override {
    on_loop([this] {
      api->stop();
      return 0;
    });
    guard.reset();
    io.stop();
    loop.join();
  }
  test::ApiTestClient client() {
    const unsigned port = on_loop([this] { return unsigned{api->bound_port()}; });
    auto c = test::ApiTestClient::connect(port, 5s);
    EXPECT_TRUE(c);
    EXPECT_TRUE(c->read_json());  // greeting
    return std::move(*c);
  }
};

nlohmann::json event(int i, std::size_t payload = 0) {
  return {{"class", "PING"}, {"n", i}, {"pad", std::string(payload, 'x')}};
}

}  // namespace

TEST_F(Hub, WatchReplyShowsEffectiveRates) {
  auto c = client();
  auto r =
      c.request({{"cmd", "watch"}, {"streams", {{"ping", 100}, {"device", nullptr}}}}, "WATCH");
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["enable"], true);
  EXPECT_DOUBLE_EQ((*r)["streams"]["ping"].get<double>(), 20.0);  // capped at the maximum
  EXPECT_EQ((*r)["streams"]["device"], "all");
  auto off = c.request({{"cmd", "watch"}, {"enable", false}}, "WATCH");
  ASSERT_TRUE(off);
  EXPECT_EQ((*off)["enable"], false);
  EXPECT_EQ(on_loop([this] { return hub->watchers(); }), 0u);
}

TEST_F(Hub, BadWatchRequestsAreErrors) {
  auto c = client();
  for (const nlohmann::json& bad :
       {nlohmann::json{{"cmd", "watch"}, {"streams", {"sonarr"}}},
        nlohmann::json{{"cmd", "watch"}, {"streams", {{"ping", -1}}}},
        nlohmann::json{{"cmd", "watch"}, {"streams", {{"ping", "fast"}}}},
        nlohmann::json{{"cmd", "watch"}, {"streams", 5}},
        nlohmann::json{{"cmd", "watch"}, {"streams", {1, 2}}},
        nlohmann::json{{"cmd", "watch"}, {"enable", "yes"}}}) {
    auto r = c.request(bad, "ERROR");
    ASSERT_TRUE(r) << bad.dump();
    EXPECT_FALSE((*r)["message"].get<std::string>().empty());
  }
  auto r = c.request({{"cmd", "watch"}, {"streams", {"sonarr"}}}, "ERROR");
  EXPECT_NE((*r)["message"].get<std::string>().find("known: device, ping"), std::string::npos);
}

TEST_F(Hub, EventsFollowTheClientsRate) {
  auto c = client();
  ASSERT_TRUE(
      c.request({{"cmd", "watch"}, {"streams", {{"ping", 10}, {"device", nullptr}}}}, "WATCH"));
  // 2 s of events at 100 Hz (event time, not wall time) -> about 20 at 10 Hz.
  on_loop([this] {
    for (int i = 0; i < 200; ++i) hub->publish("ping", event(i), std::int64_t{i} * 10'000'000);
    for (int i = 0; i < 5; ++i) hub->publish("device", event(1000 + i), 1);
    return 0;
  });
  int pings = 0, devices = 0, last = -1000;
  while (auto j = c.read_json(500ms)) {
    const int n = (*j)["n"];
    if (n >= 1000) {
      ++devices;
      continue;
    }
    ++pings;
    EXPECT_GE(n - last, 10) << "two pings closer than 100 ms of event time";
    last = n;
  }
  EXPECT_EQ(pings, 20);
  EXPECT_EQ(devices, 5);  // max rate 0: every event
  EXPECT_EQ(on_loop([this] { return hub->events_skipped(); }), 180u);
}

TEST_F(Hub, AClientThatNeverReadsIsDroppedAndOthersCarryOn) {
  // 16 MB of events: more than the kernel's socket buffers can hide, so the server's bounded
  // queue for the sleeper fills and it is dropped.
  auto reader = client();
  auto sleeper = client();
  ASSERT_TRUE(reader.request({{"cmd", "watch"}, {"streams", {"device"}}}, "WATCH"));
  ASSERT_TRUE(sleeper.send_line(R"({"cmd":"watch","streams":["device"]})"));
  while (on_loop([this] { return hub->watchers(); }) < 2) std::this_thread::yield();
  const auto t0 = std::chrono::steady_clock::now();
  int received = 0;
  // Batches of 160 kB fit the reader's 256 kB queue; the reader empties it between batches.
  for (int batch = 0; batch < 100; ++batch) {
    on_loop([&] {
      for (int i = 0; i < 10; ++i) hub->publish("device", event(batch * 10 + i, 16000), 1);
      return 0;
    });
    // The reader keeps up; the sleeper never reads.
    while (auto j = reader.read_json(2s)) {
      ++received;
      if (received % 10 == 0) break;
    }
  }
  while (auto j = reader.read_json(300ms)) ++received;
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(received, 1000);
  EXPECT_EQ(on_loop([this] { return api->dropped_clients(); }), 1u);
  EXPECT_EQ(on_loop([this] { return api->client_count(); }), 1u);
  EXPECT_LT(took, 20s);
  EXPECT_TRUE(sleeper.wait_closed(5s));
}
