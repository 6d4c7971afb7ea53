// `cavemap fill MAP -o OUT` (docs/fill.md): the fill layer written as a map file, the measured
// map left as it was, the merged map, and a one-line reason on every kind of bad input.
#include <chrono>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/map_file.hpp"
#include "cavemap/sim/child_process.hpp"
#include "daemon_process.hpp"
#include "fill_worlds.hpp"
#include "test_support.hpp"

namespace cavemap {
namespace {

using namespace std::chrono_literals;

struct Cli {
  test::TempDir dir;
  std::filesystem::path out = dir.path() / "cli.txt";
  int run(std::vector<std::string> args) {
    args.insert(args.begin(), (test::bin_dir() / "cavemap").string());
    std::filesystem::remove(out);
    auto c = sim::ChildProcess::spawn(args, {}, out);
    EXPECT_TRUE(c);
    return c ? c->wait_for(60s).value_or(-1) : -1;
  }
  [[nodiscard]] std::string text() const { return test::read_file(out); }
  std::string corridor_map() {
    test::SyntheticSurvey s = test::survey(test::corridor(12, 3, 2), {});
    const auto path = dir.path() / "measured.cvm";
    EXPECT_TRUE(mapping::save_map(s.measured.snapshot(), path));
    return path.string();
  }
};

TEST(CliFill, WritesTheFillLayerAndLeavesTheMapAlone) {
  Cli cli;
  const std::string map = cli.corridor_map();
  const std::string before = test::read_file(map);
  const std::string out = (cli.dir.path() / "fill.cvm").string();
  const std::string merged = (cli.dir.path() / "merged.cvm").string();
  ASSERT_EQ(cli.run({"fill", map, "-o", out, "--merged", merged, "--direction", "0,1,0", "--json"}),
            0)
      << cli.text();
  EXPECT_EQ(test::read_file(map), before);
  const auto j = nlohmann::json::parse(cli.text(), nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << cli.text();
  EXPECT_EQ(j["type"], "fill");
  EXPECT_GT(j["cells_filled"].get<std::uint64_t>(), 1000U);
  auto fill = mapping::load_map<mapping::kDefaultBrickLog2>(out);
  ASSERT_TRUE(fill) << fill.error();
  EXPECT_EQ(fill->stats(true).known_cells, j["cells_filled"].get<std::uint64_t>());
  auto m = mapping::load_map<mapping::kDefaultBrickLog2>(merged);
  auto measured = mapping::load_map<mapping::kDefaultBrickLog2>(map);
  ASSERT_TRUE(m && measured);
  EXPECT_EQ(m->stats(true).known_cells,
            measured->stats(true).known_cells + j["cells_filled"].get<std::uint64_t>());

  // Every flag, and the readable summary; confidence fills the same cells.
  ASSERT_EQ(cli.run({"fill",
                     map,
                     "-o",
                     out,
                     "--axis",
                     "z",
                     "--threshold",
                     "0.75",
                     "--cluster-radius",
                     "0.2",
                     "--cutoff-angle",
                     "20",
                     "--max-gap",
                     "4",
                     "--min-cluster-cells",
                     "1",
                     "--interpolation",
                     "confidence",
                     "--confidence-length",
                     "0.5",
                     "--direction",
                     "cells",
                     "--segment-length",
                     "10"}),
            0)
      << cli.text();
  EXPECT_NE(cli.text().find("filled "), std::string::npos) << cli.text();
  EXPECT_NE(cli.text().find("wrote " + out), std::string::npos) << cli.text();

  // V* from a track file.
  const auto track = cli.dir.path() / "track.csv";
  std::ofstream(track) << "# x,y,z\n0,0,1\n0,6,1\n\n0,12,1  # the end\n";
  EXPECT_EQ(cli.run({"fill", map, "-o", out, "--direction", "track", "--track", track.string()}), 0)
      << cli.text();
}

TEST(CliFill, BadInputIsAOneLineReason) {
  Cli cli;
  const std::string map = cli.corridor_map();
  const std::string out = (cli.dir.path() / "fill.cvm").string();
  const auto fails = [&](std::vector<std::string> args, const std::string& reason) {
    EXPECT_NE(cli.run(std::move(args)), 0) << reason;
    EXPECT_NE(cli.text().find(reason), std::string::npos) << cli.text();
  };
  fails({"fill", (cli.dir.path() / "nope.cvm").string(), "-o", out}, "nope.cvm");
  const auto junk = cli.dir.path() / "junk.cvm";
  std::ofstream(junk) << "not a map";
  fails({"fill", junk.string(), "-o", out}, "junk.cvm");
  fails({"fill", map}, "--output");
  fails({"fill", map, "-o", map}, "would overwrite the measured map");
  fails({"fill", map, "-o", out, "--merged", map}, "would overwrite the measured map");
  fails({"fill", map, "-o", out, "--merged", out}, "must be different files");
  fails({"fill", map, "-o", out, "--threshold", "0.3"}, "threshold 0.3");
  fails({"fill", map, "-o", out, "--cutoff-angle", "95"}, "cutoff_angle_deg");
  fails({"fill", map, "-o", out, "--max-gap", "-1"}, "max_gap_m");
  fails({"fill", map, "-o", out, "--axis", "w"}, "--axis");
  fails({"fill", map, "-o", out, "--interpolation", "cubic"}, "--interpolation");
  fails({"fill", map, "-o", out, "--direction", "north"}, "--direction \"north\"");
  fails({"fill", map, "-o", out, "--direction", "0,0,0"}, "non-zero");
  fails({"fill", map, "-o", out, "--direction", "track"}, "needs --track");
  fails({"fill", map, "-o", out, "--direction", "track", "--track", "/nonexistent/t.csv"},
        "cannot open the track");
  const auto track = cli.dir.path() / "bad.csv";
  std::ofstream(track) << "0,0,0\n1;2;3\n";
  fails({"fill", map, "-o", out, "--direction", "track", "--track", track.string()},
        "bad.csv:2: expected x,y,z");
  std::ofstream(track) << "0,0,0\n";
  fails({"fill", map, "-o", out, "--direction", "track", "--track", track.string()},
        "at least two points");
  std::ofstream(track) << "0,0,0\n1,2,3 4\n";
  fails({"fill", map, "-o", out, "--direction", "track", "--track", track.string()},
        "trailing text");
  fails({"fill", map, "-o", "/nonexistent/dir/fill.cvm"}, "/nonexistent/dir");
}

TEST(DaemonFill, FillsTheLiveMapIntoTheStateDirectory) {
  // cavemapd continues from the map in its state directory; `fill` fills a snapshot of it.
  test::DaemonProcess d;
  std::filesystem::create_directories(d.state_dir());
  test::SyntheticSurvey s = test::survey(test::corridor(12, 3, 2), {});
  ASSERT_TRUE(mapping::save_map(s.measured.snapshot(), d.state_dir() / "map.cvm"));
  ASSERT_TRUE(d.start({{"map", {{"fill", {{"direction", {0, 1, 0}}, {"keep_files", 3}}}}}}))
      << d.error();
  auto c = d.connect();
  ASSERT_TRUE(c) << d.output();
  // The worker publishes the loaded map shortly after start: until then, "no map yet".
  std::optional<nlohmann::json> r;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < deadline) {
    ASSERT_TRUE(c->send_line(R"({"cmd":"fill"})"));
    r = c->read_json(30s);
    ASSERT_TRUE(r);
    if ((*r)["class"] == "FILL") break;
    ASSERT_NE((*r)["message"].get<std::string>().find("no map yet"), std::string::npos) << *r;
  }
  ASSERT_EQ((*r)["class"], "FILL") << *r;
  const std::string file = (*r)["file"];
  EXPECT_TRUE(std::filesystem::exists(d.state_dir() / file)) << file;
  EXPECT_GT((*r)["cells_filled"].get<std::uint64_t>(), 1000U);
  auto status = c->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["fill"]["last_file"], file) << *status;
  EXPECT_EQ(d.stop(), 0);
}

}  // namespace
}  // namespace cavemap
