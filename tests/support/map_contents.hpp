#pragma once
// A map file decoded for comparison: its header, brick keys and every cell, so that tests can
// say that a map rebuilt from a log is the live one, cell for cell.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "cavemap/mapping/map_file.hpp"

namespace cavemap::test {

struct MapContents {
  mapping::MapFileHeader header;
  std::vector<mapping::BrickKey> keys;
  std::vector<std::uint8_t> cells;  // every brick's cells, in file order
};

// Fails the current test (and returns what it read) when the file does not decode.
[[nodiscard]] MapContents read_map(const std::filesystem::path& file);

// The same map parameters, brick size and count, brick keys in order and every cell byte for
// byte. The header's map version is not compared: it counts a daemon's snapshot publications,
// which an offline build does not make.
void expect_same_map(const MapContents& expected, const MapContents& actual);

}  // namespace cavemap::test
