#include "map_contents.hpp"

#include <gtest/gtest.h>

namespace cavemap::test {

MapContents read_map(const std::filesystem::path& file) {
  MapContents m;
  auto bytes = mapping::read_file_bytes(file);
  EXPECT_TRUE(bytes) << bytes.error();
  if (!bytes) return m;
  auto dec = mapping::MapFileDecoder::open(*bytes);
  EXPECT_TRUE(dec) << dec.error();
  if (!dec) return m;
  m.header = dec->header();
  std::vector<std::uint8_t> brick(dec->brick_cells());
  mapping::BrickKey key;
  while (true) {
    auto more = dec->next(key, brick.data());
    EXPECT_TRUE(more) << more.error();
    if (!more || !*more) break;
    m.keys.push_back(key);
    m.cells.insert(m.cells.end(), brick.begin(), brick.end());
  }
  return m;
}

void expect_same_map(const MapContents& expected, const MapContents& actual) {
  EXPECT_EQ(actual.header.params, expected.header.params);
  EXPECT_EQ(actual.header.brick_log2, expected.header.brick_log2);
  EXPECT_EQ(actual.header.bricks, expected.header.bricks);
  ASSERT_EQ(actual.keys.size(), expected.keys.size());
  for (std::size_t i = 0; i < expected.keys.size(); ++i) {
    ASSERT_EQ(actual.keys[i], expected.keys[i]) << "brick " << i;
  }
  ASSERT_EQ(actual.cells.size(), expected.cells.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < expected.cells.size(); ++i) {
    differing += actual.cells[i] != expected.cells[i];
  }
  EXPECT_EQ(differing, 0u) << "of " << expected.cells.size() << " cells";
  EXPECT_GT(expected.keys.size(), 0u);
}

}  // namespace cavemap::test
