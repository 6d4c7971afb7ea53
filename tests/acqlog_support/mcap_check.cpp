#include "mcap_check.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

#include "cavemap/sim/child_process.hpp"
#include "test_support.hpp"

namespace cavemap::test {
namespace {

namespace fs = std::filesystem;
namespace mcap = protocol::mcap;

class Collect final : public mcap::McapVisitor {
 public:
  explicit Collect(LogContents& out) : out_(out) {}
  void on_message(const mcap::MessageView& m, const mcap::Channel& c,
                  const mcap::MessagePosition&) override {
    out_.topics[c.topic].push_back({m.log_time, m.publish_time, m.sequence,
                                    protocol::ByteVector(m.data.begin(), m.data.end())});
  }

 private:
  LogContents& out_;
};

fs::path find_node() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/usr/local/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (!dir.empty() && fs::exists(fs::path(dir) / "node")) return fs::path(dir) / "node";
  }
  return {};
}

}  // namespace

protocol::ByteVector LogContents::concatenated(const std::string& topic) const {
  protocol::ByteVector out;
  if (auto it = topics.find(topic); it != topics.end()) {
    for (const LoggedPiece& p : it->second) out.insert(out.end(), p.bytes.begin(), p.bytes.end());
  }
  return out;
}

std::vector<nlohmann::json> LogContents::json(const std::string& topic) const {
  std::vector<nlohmann::json> out;
  if (auto it = topics.find(topic); it != topics.end()) {
    for (const LoggedPiece& p : it->second) {
      out.push_back(nlohmann::json::parse(protocol::as_chars(p.bytes)));
    }
  }
  return out;
}

LogContents read_log(const fs::path& file) {
  const std::string text = read_file(file);
  LogContents out;
  Collect c(out);
  auto r = mcap::scan(protocol::as_bytes(text), c);
  EXPECT_TRUE(r) << file << ": " << (r ? "" : r.error().message);
  if (r) out.scan = *r;
  return out;
}

std::vector<fs::path> log_files(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".mcap") files.push_back(e.path());
  }
  // cavemap-YYYYmmddTHHMMSSZ.mcap, then -2, -3 within one second.
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    const std::string sa = a.stem().string(), sb = b.stem().string();
    return sa.size() != sb.size() && sa.substr(0, 24) == sb.substr(0, 24) ? sa.size() < sb.size()
                                                                          : sa < sb;
  });
  return files;
}

void expect_mcap_core_agrees(const fs::path& file) {
  const fs::path node = find_node();
  const fs::path script = source_dir() / "tests/node/check_mcap.mjs";
  ASSERT_FALSE(node.empty()) << "node is not installed (./setup.sh deps installs it)";
  ASSERT_TRUE(fs::exists(source_dir() / "tests/node/node_modules/@mcap/core"))
      << "@mcap/core is missing: run `npm ci` in tests/node (./setup.sh test does)";
  TempDir tmp;
  const fs::path out = tmp / "node.out";
  auto child = sim::ChildProcess::spawn({node.string(), script.string(), file.string()}, {}, out);
  ASSERT_TRUE(child) << child.error();
  const auto rc = child->wait_for(std::chrono::seconds(60));
  const std::string text = read_file(out);
  ASSERT_EQ(rc, std::optional<int>(0)) << "@mcap/core could not read " << file << ":\n" << text;
  nlohmann::json js;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line[0] == '{') js = nlohmann::json::parse(line);
  }
  ASSERT_TRUE(js.is_object()) << text;

  const LogContents ours = read_log(file);
  auto compare = [&](const nlohmann::json& theirs, const char* how) {
    std::uint64_t total = 0;
    for (const auto& [topic, pieces] : ours.topics) {
      ASSERT_TRUE(theirs["topics"].contains(topic)) << how << ": @mcap/core misses " << topic;
      const auto& t = theirs["topics"][topic];
      std::uint32_t crc = 0;
      std::uint64_t crc_sum = 0;
      std::uint64_t bytes = 0;
      std::uint64_t min_time = UINT64_MAX, max_time = 0;
      for (const LoggedPiece& p : pieces) {
        crc = mcap::crc32(p.bytes, crc);
        crc_sum += mcap::crc32(p.bytes);
        bytes += p.bytes.size();
        min_time = std::min(min_time, p.utc_ns);
        max_time = std::max(max_time, p.utc_ns);
      }
      EXPECT_EQ(t["count"].get<std::uint64_t>(), pieces.size()) << how << " " << topic;
      EXPECT_EQ(t["bytes"].get<std::uint64_t>(), bytes) << how << " " << topic;
      // In file order when streaming; the indexed reader goes by log time.
      if (std::string_view(how) == "streaming") {
        EXPECT_EQ(t["crc"].get<std::uint32_t>(), crc) << how << " " << topic;
      }
      EXPECT_EQ(t["crc_sum"].get<std::uint64_t>(), crc_sum) << how << " " << topic;
      EXPECT_EQ(t["min_time"].get<std::string>(), std::to_string(min_time)) << how << " " << topic;
      EXPECT_EQ(t["max_time"].get<std::string>(), std::to_string(max_time)) << how << " " << topic;
      total += pieces.size();
    }
    EXPECT_EQ(theirs["messages"].get<std::uint64_t>(), total) << how;
    EXPECT_EQ(theirs["topics"].size(), ours.topics.size()) << how;
  };
  compare(js["stream"], "streaming");
  if (ours.scan.complete) {
    EXPECT_TRUE(js["stream"]["done"].get<bool>());
    ASSERT_TRUE(js.contains("indexed") && js["indexed"].is_object())
        << file << " is complete but @mcap/core did not read it as indexed: " << js.dump();
    compare(js["indexed"], "indexed");
  }
}

}  // namespace cavemap::test
