// The pose Component in cavemapd's shape: synthetic records on a drivers::Bus, the event loop
// run with deadlines, rays out through a sink, state and sigma in status().
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "api_test_client.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/pose_component.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "pose_test_records.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace tp = cavemap::test::pose;

namespace {

constexpr double kLat0 = 36.0455;
constexpr double kLon0 = 14.1945;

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
        pose(context) {}
  boost::asio::io_context io;
  daemon::DaemonConfig config;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  daemon::ApiServer api;
  daemon::WatchHub watch;
  daemon::AppContext context;
  daemon::PoseComponent pose;
};

// These tests are about the wait and its bound: every source is waited for, none held.
daemon::DaemonConfig relative_config() {
  daemon::DaemonConfig c;
  c.pose.max_wait_ms = 200.0;
  c.pose.hold_tolerance = 0.0;
  c.api.port = 0;  // any free port, for the tests that connect
  return c;
}

}  // namespace

TEST(PoseComponent, PlacesRaysFromTheBusAndReportsStateAndSigma) {
  Harness h(relative_config());
  std::vector<mapping::PlacedRay> rays;
  std::optional<mapping::pose::GeoAnchor> anchor;
  h.pose.add_ray_sink([&](const mapping::PlacedRay& r) { rays.push_back(r); });
  h.pose.add_anchor_listener([&](const mapping::pose::GeoAnchor& a) { anchor = a; });
  EXPECT_EQ(h.pose.name(), "pose");

  // Before anything arrives: unknown, and said so.
  auto status = h.pose.status();
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["state"]["known"], false);
  EXPECT_EQ((*status)["state"]["reason"], "no_anchor");
  EXPECT_TRUE((*status)["anchor"].is_null());
  EXPECT_NE(h.pose.status_line().find("unknown"), std::string::npos);

  h.pose.start();
  const std::int64_t t0 = steady_now();
  const tp::Geo boat = tp::offset_geo(kLat0, kLon0, 38.4, 0.0, 0.0);
  h.bus.publish("gps", tp::fix(t0, boat.lat, boat.lon, 38.4));
  ASSERT_TRUE(anchor);
  EXPECT_DOUBLE_EQ(anchor->lat_deg, boat.lat);
  h.bus.publish("tether", tp::offset(t0, 30.0, 40.0, 8.0, 'T'));
  h.bus.publish("rov", tp::rov(t0, 8.0, 90.0));
  h.bus.publish("sonar", tp::ping(t0 + 10 * tp::kMs, 4800));
  // A ray whose later measurements never come is placed by the timer once the wait is over.
  EXPECT_TRUE(rays.empty());
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return !rays.empty(); }, 5s));
  ASSERT_EQ(rays.size(), 1u);
  EXPECT_NEAR(rays[0].origin.x, 40.0, 1e-6);
  EXPECT_NEAR(rays[0].origin.y, 30.0, 1e-6);
  EXPECT_NEAR(rays[0].origin.z, -8.0, 1e-12);
  EXPECT_NEAR(rays[0].direction.y, -1.0, 1e-9);  // facing east, starboard beam points south
  EXPECT_EQ(h.pose.pipeline().rays().waited_out, 1u);

  status = h.pose.status();
  const nlohmann::json& s = (*status)["state"];
  EXPECT_EQ(s["known"], true) << status->dump();
  EXPECT_NEAR(s["x"].get<double>(), 40.0, 1e-6);
  EXPECT_NEAR(s["depth_m"].get<double>(), 8.0, 1e-12);
  EXPECT_EQ(s["heading_source"], "true");
  EXPECT_GT(s["sigma_m"].get<double>(), 0.0);
  EXPECT_NEAR(s["lat_deg"].get<double>(), kLat0, 1e-3);
  EXPECT_EQ((*status)["anchor"]["source"], "gps");
  EXPECT_EQ((*status)["tether_mode"], "relative");
  EXPECT_EQ((*status)["rays"]["placed"], 1);
  EXPECT_EQ((*status)["rays"]["pending"], 0);
  EXPECT_EQ((*status)["inputs"]["gps"]["accepted"], 1);
  EXPECT_EQ((*status)["inputs"]["sonar"]["accepted"], 1);
  EXPECT_EQ((*status)["channels"]["depth"]["samples"], 1);
  EXPECT_NE(h.pose.status_line().find("sigma"), std::string::npos);
  EXPECT_EQ(h.pose.pose_json()["class"], "POSE");

  // Rejections show by reason.
  h.bus.publish("rov", tp::rov(t0 + 20 * tp::kMs, std::nan(""), 90.0));
  EXPECT_EQ((*h.pose.status())["inputs"]["rov"]["rejected_by_reason"]["not_finite"], 1);

  // A late listener hears the anchor at once.
  bool late = false;
  h.pose.add_anchor_listener([&](const mapping::pose::GeoAnchor&) { late = true; });
  EXPECT_TRUE(late);
}

TEST(PoseComponent, StopPlacesWhatIsWaitingAndStopsListening) {
  daemon::DaemonConfig c = relative_config();
  c.pose.max_wait_ms = 60'000.0;  // nothing leaves by the timer in this test
  Harness h(c);
  std::size_t placed = 0;
  h.pose.add_ray_sink([&](const mapping::PlacedRay&) { ++placed; });
  h.pose.start();
  const std::int64_t t0 = steady_now();
  h.bus.publish("gps", tp::fix(t0, kLat0, kLon0));
  h.bus.publish("tether", tp::offset(t0, 1.0, 1.0, 2.0));
  h.bus.publish("rov", tp::rov(t0, 2.0, 0.0));
  h.bus.publish("sonar", tp::ping(t0 + tp::kMs, 3200));
  h.bus.publish("sonar", tp::ping(t0 + 2 * tp::kMs, 3232));
  test::run_for(h.io, 50ms);
  EXPECT_EQ(placed, 0u);
  EXPECT_EQ(h.pose.pipeline().pending(), 2u);
  h.pose.stop();
  EXPECT_EQ(placed, 2u);  // nothing lost at shutdown
  EXPECT_EQ(h.pose.pipeline().rays().forced, 2u);
  h.bus.publish("sonar", tp::ping(t0 + 3 * tp::kMs, 3264));
  EXPECT_EQ(h.pose.pipeline().rays().pings, 2u);  // no longer subscribed
  h.pose.stop();                                  // idempotent
}

TEST(PoseComponent, StreamsTheStateOfEachPlacedRayToWatchers) {
  Harness h(relative_config());
  h.api.start();
  h.pose.start();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return h.api.bound_port() != 0; }, 5s));
  const unsigned port = h.api.bound_port();

  // The client blocks, so it lives on its own thread; the loop runs here.
  std::atomic<bool> subscribed{false}, done{false};
  nlohmann::json event;
  std::thread client_thread([&] {
    auto client = test::ApiTestClient::connect(port, 5s);
    if (client && client->read_json() &&  // the greeting
        client->request({{"cmd", "watch"}, {"streams", {"pose"}}}, "WATCH")) {
      subscribed = true;
      while (auto e = client->read_json(5s)) {
        if ((*e)["class"] == "POSE") {
          event = *e;
          break;
        }
      }
    }
    done = true;
  });
  test::run_until(
      h.io, [&] { return subscribed || done; }, 10s);
  if (!subscribed) {
    test::run_until(
        h.io, [&] { return done.load(); }, 10s);
    h.api.stop();
    client_thread.join();
    FAIL() << "the client could not subscribe to the pose stream";
  }
  const std::int64_t t0 = steady_now();
  h.bus.publish("gps", tp::fix(t0, kLat0, kLon0));
  h.bus.publish("tether", tp::offset(t0, 3.0, 4.0, 6.0));
  h.bus.publish("rov", tp::rov(t0, 6.0, 180.0));
  h.bus.publish("sonar", tp::ping(t0, 3200));  // everything it needs is in: placed at once
  EXPECT_EQ(h.pose.pipeline().rays().placed, 1u);
  const bool got = test::run_until(
      h.io, [&] { return done.load(); }, 10s);
  h.api.stop();
  client_thread.join();
  ASSERT_TRUE(got);
  ASSERT_EQ(event.value("class", ""), "POSE") << event.dump();
  EXPECT_NEAR(event["state"]["x"].get<double>(), 4.0, 1e-6);
  EXPECT_NEAR(event["state"]["heading_deg"].get<double>(), 180.0, 1e-9);
  EXPECT_NEAR(event["ray"]["direction"][1].get<double>(), -1.0, 1e-9);  // ahead is south
  EXPECT_NEAR(event["time"].get<double>(), static_cast<double>(tp::kUtcEpochNs + t0) * 1e-9, 1e-3);
  EXPECT_EQ(h.watch.events_published(), 1u);
}
