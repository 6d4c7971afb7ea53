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
  ASSERT_TRUE(d.start(nlohmann::json::object())) << d.error();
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
