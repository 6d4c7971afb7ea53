// Map files: round trips (octree, array, across brick sizes), and a clear error for every kind of
// damage: truncation at every length, every flipped byte, and each field made invalid under a
// valid checksum.
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <zlib.h>

#include "cavemap/mapping/map_file.hpp"
#include "test_support.hpp"

namespace cavemap::mapping {
namespace {

OctreeMap sample_map() {
  MapParams p;
  p.resolution_m = 0.25;
  p.scale = LogOddsScale::with_clamps(0.2, 0.9);
  p.anchor = GeoAnchor{36.0832, 14.2415, -3.5};  // Gozo
  OctreeMap m(p);
  std::mt19937 rng(1);
  for (int i = 0; i < 500; ++i) {
    m.update({static_cast<int>(rng() % 40) - 20, static_cast<int>(rng() % 40) - 20,
              static_cast<int>(rng() % 10) - 5},
             static_cast<int>(rng() % 41) - 20);
  }
  m.set({-1000000, 5, 7}, 250);  // far away, above the clamp
  return m;
}

template <class A, class B>
void expect_same_cells(const A& a, const B& b) {
  std::uint64_t n = 0;
  a.for_each_brick([&](const auto& brick) {
    for (int i = 0; i < (1 << (3 * A::kBrickLog2)); ++i) {
      const CellKey k = BrickGeometry<A::kBrickLog2>::cell_at(brick.key, i);
      ASSERT_EQ(b.get(k), brick.cells[i]);
      n += brick.cells[i] != kUnknownCell;
    }
  });
  EXPECT_EQ(n, b.stats(true).known_cells);
}

// Rewrites the checksums of a (tampered) file so that only the field under test is wrong.
void fix_crcs(std::vector<std::uint8_t>& f) {
  if (f.size() < kMapFileHeaderSize + 4) return;
  const auto h = static_cast<std::uint32_t>(::crc32_z(0, f.data(), 100));
  std::memcpy(f.data() + 100, &h, 4);
  const auto c = static_cast<std::uint32_t>(::crc32_z(0, f.data(), f.size() - 4));
  std::memcpy(f.data() + f.size() - 4, &c, 4);
}

std::string map_file_error_of(const std::vector<std::uint8_t>& f) {
  auto r = decode_map<kDefaultBrickLog2>(f);
  return r ? std::string("(loaded)") : r.error();
}

TEST(MapFile, RoundTripKeepsEverything) {
  OctreeMap m = sample_map();
  const auto s = m.snapshot();
  const auto bytes = encode_map(s);
  auto back = decode_map<kDefaultBrickLog2>(bytes);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->params(), s.params());
  EXPECT_EQ(back->version(), s.version() + 1);
  EXPECT_EQ(back->stats().bricks, s.stats().bricks);
  expect_same_cells(s, *back);
  // Deterministic: the same map, the same bytes.
  EXPECT_EQ(encode_map(back->snapshot()).size(), bytes.size());
  EXPECT_EQ(encode_map(s), bytes);
}

TEST(MapFile, LoadsIntoOtherBrickSizes) {
  OctreeMap m = sample_map();
  const auto bytes = encode_map(m.snapshot());
  auto big = decode_map<5>(bytes);
  ASSERT_TRUE(big) << big.error();
  expect_same_cells(m.snapshot(), *big);
  auto tiny = decode_map<1>(bytes);
  ASSERT_TRUE(tiny) << tiny.error();
  expect_same_cells(m.snapshot(), *tiny);
  // And back down again.
  auto again = decode_map<kDefaultBrickLog2>(encode_map(big->snapshot()));
  ASSERT_TRUE(again) << again.error();
  expect_same_cells(m.snapshot(), *again);
}

TEST(MapFile, DenseArrayRoundTripAndInterchange) {
  MapParams p;
  p.resolution_m = 0.05;
  DenseArrayMap a(p, {-20, -10, -3}, {40, 30, 9});
  std::mt19937 rng(4);
  for (int i = 0; i < 800; ++i) {
    a.update({static_cast<int>(rng() % 40) - 20, static_cast<int>(rng() % 30) - 10,
              static_cast<int>(rng() % 9) - 3},
             static_cast<int>(rng() % 31) - 15);
  }
  const auto bytes = encode_map(a);
  auto as_array = decode_dense_map(bytes);
  ASSERT_TRUE(as_array) << as_array.error();
  auto as_octree = decode_map<4>(bytes);
  ASSERT_TRUE(as_octree) << as_octree.error();
  std::uint64_t n = 0;
  a.for_each_known_cell([&](CellKey k, std::uint8_t v) {
    ++n;
    ASSERT_EQ(as_array->get(k), v);
    ASSERT_EQ(as_octree->get(k), v);
  });
  EXPECT_EQ(n, as_octree->stats(true).known_cells);
  EXPECT_EQ(as_array->params(), p);
}

TEST(MapFile, EmptyMapRoundTrips) {
  OctreeMap m;
  auto back = decode_map<kDefaultBrickLog2>(encode_map(m.snapshot()));
  ASSERT_TRUE(back) << back.error();
  EXPECT_TRUE(back->empty());
  EXPECT_FALSE(back->params().anchor);
}

TEST(MapFile, SaveAndLoadThroughTheFileSystem) {
  test::TempDir dir;
  OctreeMap m = sample_map();
  const auto path = dir / "map.cvm";
  ASSERT_TRUE(save_map(m.snapshot(), path));
  EXPECT_FALSE(std::filesystem::exists(dir / "map.cvm.tmp"));
  auto back = load_map<kDefaultBrickLog2>(path);
  ASSERT_TRUE(back) << back.error();
  expect_same_cells(m.snapshot(), *back);
  auto header = read_map_header(path);
  ASSERT_TRUE(header) << header.error();
  EXPECT_EQ(header->bricks, m.stats().bricks);
  EXPECT_EQ(header->params, m.params());
  // Missing file: the path and the reason.
  auto missing = load_map<kDefaultBrickLog2>(dir / "nope.cvm");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("nope.cvm"), std::string::npos);
  EXPECT_NE(missing.error().find("cannot open"), std::string::npos);
  // A directory that cannot be written.
  auto unwritable = save_map(m.snapshot(), dir / "no-such-dir" / "map.cvm");
  ASSERT_FALSE(unwritable);
  EXPECT_NE(unwritable.error().find("cannot create"), std::string::npos);
}

TEST(MapFile, EveryTruncationFailsClearly) {
  OctreeMap m;
  m.set({1, 2, 3}, 200);
  m.set({-9, 2, 3}, 20);
  const auto bytes = encode_map(m.snapshot());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(n));
    const std::string e = map_file_error_of(cut);
    EXPECT_NE(e.find("truncated"), std::string::npos) << n << " bytes: " << e;
  }
  EXPECT_EQ(map_file_error_of(bytes), "(loaded)");
}

TEST(MapFile, EveryFlippedByteIsDetected) {
  OctreeMap m;
  for (int i = 0; i < 30; ++i) m.set({i * 3, -i, i % 4}, static_cast<std::uint8_t>(100 + i));
  const auto bytes = encode_map(m.snapshot());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (const int bit : {0x01, 0x80}) {
      auto bad = bytes;
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ bit);
      const std::string e = map_file_error_of(bad);
      EXPECT_NE(e, "(loaded)") << "flip at " << i;
      if (i < 8) {
        EXPECT_NE(e.find("bad magic"), std::string::npos) << e;
      } else if (i < 100 + 4 || i >= bytes.size() - 4) {
        // Header fields or a checksum: named as such, or as the field the flip broke.
        EXPECT_FALSE(e.empty());
      } else {
        EXPECT_NE(e.find("checksum mismatch"), std::string::npos) << i << ": " << e;
      }
    }
  }
}

TEST(MapFile, TrailingBytesAreRefused) {
  OctreeMap m;
  m.set({0, 0, 0}, 1);
  auto bytes = encode_map(m.snapshot());
  bytes.push_back(0);
  EXPECT_NE(map_file_error_of(bytes).find("bytes after the end"), std::string::npos)
      << map_file_error_of(bytes);
}

TEST(MapFile, NotAMapFile) {
  const std::string text = "{\"this\": \"is json\"}";
  const std::vector<std::uint8_t> bytes(text.begin(), text.end());
  EXPECT_NE(map_file_error_of(bytes).find("not a cavemap map file"), std::string::npos);
  EXPECT_NE(map_file_error_of({}).find("truncated"), std::string::npos);
}

// A field made invalid under valid checksums: the error names the field.
struct Tamper {
  const char* name;
  void (*edit)(std::vector<std::uint8_t>&);
  const char* expect;
};

void put_f64(std::vector<std::uint8_t>& f, std::size_t at, double v) {
  std::memcpy(f.data() + at, &v, 8);
}
void put_u64(std::vector<std::uint8_t>& f, std::size_t at, std::uint64_t v) {
  std::memcpy(f.data() + at, &v, 8);
}
void put_u32(std::vector<std::uint8_t>& f, std::size_t at, std::uint32_t v) {
  std::memcpy(f.data() + at, &v, 4);
}

TEST(MapFile, InvalidFieldsUnderValidChecksums) {
  OctreeMap m = sample_map();
  const auto good = encode_map(m.snapshot());
  const Tamper cases[] = {
      {"version", [](auto& f) { put_u32(f, 8, 2); }, "unsupported map file version 2"},
      {"header size", [](auto& f) { put_u32(f, 12, 50); }, "header size"},
      {"resolution", [](auto& f) { put_f64(f, 16, 0.0); }, "resolution"},
      {"nan resolution", [](auto& f) { put_f64(f, 16, std::nan("")); }, "resolution"},
      {"step", [](auto& f) { put_f64(f, 24, -1.0); }, "log-odds step"},
      {"clamp low", [](auto& f) { f[32] = 200; }, "clamps"},
      {"clamp high", [](auto& f) { f[33] = 3; }, "clamps"},
      {"brick size", [](auto& f) { f[34] = 9; }, "brick size"},
      {"flags", [](auto& f) { f[35] |= 0x10; }, "unknown flags"},
      {"anchor", [](auto& f) { put_f64(f, 40, 123.0); }, "geodetic anchor"},
      {"brick count", [](auto& f) { put_u64(f, 72, 3); }, "does not hold"},
      {"huge brick count", [](auto& f) { put_u64(f, 72, ~0ULL / 2); }, "load limit"},
      {"stored size", [](auto& f) { put_u64(f, 88, 1u << 30); }, "truncated"},
      {"compression", [](auto& f) { put_u32(f, 96, 7); }, "unknown compression"},
      {"extra payload",
       [](auto& f) {
         std::uint64_t n;
         std::memcpy(&n, f.data() + 72, 8);
         put_u64(f, 72, n - 1);
         put_u64(f, 80, (n - 1) * (12 + (1u << (3 * kDefaultBrickLog2))));
       },
       "more than the bricks it declares"},
      {"short payload",
       [](auto& f) {
         std::uint64_t n;
         std::memcpy(&n, f.data() + 72, 8);
         put_u64(f, 72, n + 1);
         put_u64(f, 80, (n + 1) * (12 + (1u << (3 * kDefaultBrickLog2))));
       },
       "payload ends early"},
  };
  for (const Tamper& t : cases) {
    auto f = good;
    t.edit(f);
    fix_crcs(f);
    const std::string e = map_file_error_of(f);
    EXPECT_NE(e.find(t.expect), std::string::npos) << t.name << ": " << e;
  }
}

TEST(MapFile, BrickOrderAndRepetitionAreChecked) {
  // Uncompressed files, built by hand, so that brick records can be reordered.
  const auto file_of = [](std::vector<BrickKey> keys) {
    MapFileEncoder enc(MapParams{}, 1, 1, /*compress=*/false);
    std::uint8_t cells[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    for (const BrickKey k : keys) enc.add_brick(k, cells);
    return enc.finish();
  };
  EXPECT_EQ(map_file_error_of(file_of({{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}})), "(loaded)");
  EXPECT_NE(map_file_error_of(file_of({{1, 0, 0}, {0, 0, 0}})).find("out of order or repeated"),
            std::string::npos);
  EXPECT_NE(map_file_error_of(file_of({{4, 4, 4}, {4, 4, 4}})).find("out of order or repeated"),
            std::string::npos);
  // A brick whose cells would lie outside the 32-bit key range.
  EXPECT_NE(map_file_error_of(file_of({{1 << 30, 0, 0}})).find("outside the cell key range"),
            std::string::npos);
  // And an uncompressed file loads like a compressed one.
  auto ok = decode_map<kDefaultBrickLog2>(file_of({{0, 0, 0}, {-1, -1, -1}}));
  ASSERT_TRUE(ok) << ok.error();
  EXPECT_EQ(ok->get({1, 1, 1}), 8);
  EXPECT_EQ(ok->get({-2, -2, -2}), 1);
}

TEST(MapFile, LoadLimitsBoundMemory) {
  OctreeMap m = sample_map();
  const auto bytes = encode_map(m.snapshot());
  MapLoadLimits tight;
  tight.max_cells = 64;
  auto r = decode_map<kDefaultBrickLog2>(bytes, tight);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("load limit"), std::string::npos) << r.error();
}

// Two cells at opposite corners of the key range: each side of the box around them fits in an
// int32, but their product (about 2^93 cells) does not fit in 64 bits. Wrapped, it once passed
// the limit and sized the array far below what its sides address (found by fuzz_map_file).
TEST(MapFile, ADenseArrayWhoseCellCountOverflowsIsRefused) {
  OctreeMap m;
  constexpr int kFar = (1 << 30) - 64;
  m.set({-kFar, -kFar, -kFar}, 200);
  m.set({kFar, kFar, kFar}, 200);
  auto r = decode_dense_map(encode_map(m.snapshot()));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("would need"), std::string::npos) << r.error();
  constexpr int kLongestSide = std::numeric_limits<std::int32_t>::max();
  EXPECT_THROW(DenseArrayMap(MapParams{}, {0, 0, 0}, {kLongestSide, kLongestSide, 4}),
               std::length_error);
}

}  // namespace
}  // namespace cavemap::mapping
