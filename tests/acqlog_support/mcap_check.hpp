#pragma once
// Test helpers for acquisition logs: read a log with our reader into per-device byte streams,
// and prove that the official MCAP reader (@mcap/core under Node.js, tests/node/) reads the
// same file the same way.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/acqlog/mcap_reader.hpp"

namespace cavemap::test {

struct LoggedPiece {
  std::uint64_t utc_ns = 0;
  std::uint64_t mono_ns = 0;
  std::uint32_t sequence = 0;
  protocol::ByteVector bytes;
};

struct LogContents {
  protocol::mcap::ScanResult scan;
  std::map<std::string, std::vector<LoggedPiece>> topics;  // every message, by topic
  [[nodiscard]] protocol::ByteVector concatenated(const std::string& topic) const;
  [[nodiscard]] std::vector<nlohmann::json> json(const std::string& topic) const;
};

// Reads a whole log with cavemap's reader (fails the test if it is not MCAP).
LogContents read_log(const std::filesystem::path& file);

// The log files in a directory, oldest first (the names sort by their UTC start time).
std::vector<std::filesystem::path> log_files(const std::filesystem::path& dir);

// Reads `file` with @mcap/core, streaming and (when complete) through its index, and expects
// per topic the same message count, byte total, data CRC and time range as cavemap's reader.
// Adds a test failure naming what differs (or that node / the package is missing).
void expect_mcap_core_agrees(const std::filesystem::path& file);

}  // namespace cavemap::test
