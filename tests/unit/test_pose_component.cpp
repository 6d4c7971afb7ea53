// The pose Component in cavemapd's shape: synthetic records on a drivers::Bus, the event loop
// run with deadlines, rays out through a sink, state and sigma in status().
#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/pose_component.hpp"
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
        api(io, config.api, nlohmann::json::object()),
        context{io, config, bus, raw_sink, api, [](std::string_view) {}},
        pose(context) {}
  boost::asio::io_context io;
  daemon::DaemonConfig config;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  daemon::ApiServer api;
  daemon::AppContext context;
  daemon::PoseComponent pose;
};

daemon::DaemonConfig relative_config() {
  daemon::DaemonConfig c;
  c.pose.max_wait_ms = 200.0;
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
