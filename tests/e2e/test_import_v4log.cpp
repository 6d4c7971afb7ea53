// cavemap import-v4log end to end: a SeaNet Pro recording becomes an acquisition log whose
// /sonar/rx messages are exactly the packets the V4LOG reader rebuilds, one per record, with
// the records' times; `cavemap decode` then decodes it like a live dive, @mcap/core reads it,
// and every failure says what was wrong without leaving a file behind.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <vector>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/seanet/v4log.hpp"
#include "cavemap/sim/child_process.hpp"
#include "mcap_check.hpp"
#include "test_support.hpp"

namespace {

using namespace cavemap;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace v4log = protocol::seanet::v4log;

fs::path golden(const char* name) {
  return test::source_dir() / "tests/golden/data/seanet-v4log" / name;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

struct Collected final : v4log::Sink {
  void on_record(const v4log::Record& r) override {
    packets.emplace_back(r.packet.begin(), r.packet.end());
    utc.push_back(r.time.utc_ns);
  }
  std::vector<protocol::ByteVector> packets;
  std::vector<std::int64_t> utc;
};

TEST(ImportV4log, EveryRecordBecomesOneSonarMessageWithItsTime) {
  test::TempDir dir;
  const fs::path in = golden("seaking_2005_like.raw");
  const fs::path out = dir.path() / "dive.mcap";
  const std::string said = test::run_cavemap({"import-v4log", in.string(), "-o", out.string()},
                                             dir.path() / "import.out", 0);
  EXPECT_NE(said.find("6 SeaNet packets (4 scanlines, 2 config records)"), std::string::npos)
      << said;

  Collected expected;
  v4log::Parser parser;
  const std::string raw = test::read_file(in);
  ASSERT_TRUE(parser.feed(protocol::as_bytes(raw), expected));
  ASSERT_TRUE(parser.finish());
  ASSERT_EQ(expected.packets.size(), 6u);

  const test::LogContents log = test::read_log(out);
  EXPECT_TRUE(log.scan.complete);
  const auto& rx = log.topics.at("/sonar/rx");
  ASSERT_EQ(rx.size(), expected.packets.size());
  for (std::size_t i = 0; i < rx.size(); ++i) {
    EXPECT_EQ(rx[i].bytes, expected.packets[i]) << i;
    EXPECT_EQ(rx[i].utc_ns, static_cast<std::uint64_t>(expected.utc[i])) << i;
    EXPECT_EQ(rx[i].sequence, i);
  }
  // The channel names the driver, so decode needs no --driver.
  bool found = false;
  for (const auto& [id, channel] : log.scan.channels) {
    if (channel.topic != "/sonar/rx") continue;
    const auto info = protocol::acqlog::raw_channel_info(channel);
    ASSERT_TRUE(info);
    EXPECT_EQ(info->driver, "seanet");
    EXPECT_EQ(info->link, "v4log:seaking_2005_like.raw");
    found = true;
  }
  EXPECT_TRUE(found);
  test::expect_mcap_core_agrees(out);

  const std::string decoded = test::run_cavemap({"decode", out.string(), "--device", "sonar"},
                                                dir.path() / "decode.out", 0);
  EXPECT_EQ(count_of(decoded, "\"type\":\"head_data\""), 4u) << decoded;
  EXPECT_NE(decoded.find("\"type\":\"bbuser\""), std::string::npos) << decoded;
  EXPECT_NE(decoded.find("\"errors\":0"), std::string::npos) << decoded;
}

TEST(ImportV4log, BadInputFailsClearlyAndLeavesNoFile) {
  test::TempDir dir;
  const fs::path out = dir.path() / "x.mcap";
  std::string said = test::run_cavemap(
      {"import-v4log", golden("bad_magic.raw").string(), "-o", out.string()}, dir.path() / "a", 1);
  EXPECT_NE(said.find("V4LOG"), std::string::npos) << said;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".part"));

  // A damaged recording keeps what was read before the damage, and says where it stopped.
  const fs::path partial = dir.path() / "partial.mcap";
  said =
      test::run_cavemap({"import-v4log", golden("truncated.raw").string(), "-o", partial.string()},
                        dir.path() / "b", 0);
  EXPECT_NE(said.find("warning"), std::string::npos) << said;
  EXPECT_NE(said.find("imported the 2 records before it"), std::string::npos) << said;
  EXPECT_EQ(test::read_log(partial).topics.at("/sonar/rx").size(), 2u);

  said = test::run_cavemap(
      {"import-v4log", (dir.path() / "missing.V4LOG").string(), "-o", out.string()},
      dir.path() / "c", 1);
  EXPECT_NE(said.find("missing.V4LOG"), std::string::npos) << said;

  // Never overwrite without being asked.
  test::run_cavemap({"import-v4log", golden("seaking_2005_like.raw").string(), "-o", out.string()},
                    dir.path() / "d", 0);
  said = test::run_cavemap(
      {"import-v4log", golden("seaking_2005_like.raw").string(), "-o", out.string()},
      dir.path() / "e", 1);
  EXPECT_NE(said.find("exists (--force replaces it)"), std::string::npos) << said;
  test::run_cavemap(
      {"import-v4log", golden("seaking_2005_like.raw").string(), "-o", out.string(), "--force"},
      dir.path() / "f", 0);
}

}  // namespace
